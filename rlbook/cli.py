"""The rlbook command: list and show problems, list and draw the thesis figures.

rlbook problems            the problem library, one line each
rlbook show sutton-cliff   a problem's map, ready to copy into GridWorld.from_text
rlbook figures             the figures that have a recipe
rlbook figure 2.8          draw a thesis figure (the same recipe the chapter uses) to a PNG
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _parser() -> argparse.ArgumentParser:
    lines = __doc__.splitlines()
    parser = argparse.ArgumentParser(
        prog="rlbook",
        description=lines[0],
        epilog="\n".join(lines[2:]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("problems", help="list the problem library")
    show = sub.add_parser("show", help="print a problem's map")
    show.add_argument("name")
    sub.add_parser("figures", help="list the figures that have a recipe")
    fig = sub.add_parser("figure", help="draw a thesis figure to a PNG file")
    fig.add_argument("id", help='a figure number such as "2.8"')
    fig.add_argument("--out", help="output file (default fig-<id>.png)")
    return parser


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from .worlds import problems

    if args.command == "problems":
        for name in problems.names():
            print(name)
        return 0
    if args.command == "show":
        try:
            print(problems.text(args.name))
        except ValueError as err:
            print(f"rlbook: {err}", file=sys.stderr)
            return 2
        return 0
    import matplotlib

    matplotlib.use("Agg")
    from . import figures

    if args.command == "figures":
        for number, summary in figures.listing().items():
            print(f"{number:>6}  {summary}")
        return 0
    if args.id not in figures.FIGURES:
        print(f"rlbook: no recipe for figure {args.id!r}; available: {', '.join(figures.FIGURES)}", file=sys.stderr)
        return 2
    out = Path(args.out or f"fig-{args.id}.png")
    if not out.parent.is_dir():
        print(f"rlbook: cannot write {out}: the folder {out.parent} does not exist", file=sys.stderr)
        return 2
    try:
        figures.figure(args.id).savefig(out, dpi=120)  # every recipe returns its Figure
    except (OSError, ValueError) as err:
        print(f"rlbook: cannot write {out}: {err}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
