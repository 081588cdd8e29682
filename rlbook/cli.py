"""The ``rlbook`` command: list and show problems, draw a thesis figure.

rlbook problems            the problem library, one line each
rlbook show sutton-cliff   a problem's map, ready to copy into GridWorld.from_text
rlbook figure 2.8          draw a thesis figure (the same recipe the chapter uses) to a PNG
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="rlbook", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("problems", help="list the problem library")
    show = sub.add_parser("show", help="print a problem's map")
    show.add_argument("name")
    fig = sub.add_parser("figure", help="draw a thesis figure to a PNG file")
    fig.add_argument("id", help='a figure number such as "2.8"')
    fig.add_argument("--out", help="output file (default fig-<id>.png)")
    args = parser.parse_args(argv)

    from .worlds import problems

    if args.command == "problems":
        for name in problems.names():
            print(name)
        return 0
    if args.command == "show":
        try:
            print(problems.text(args.name))
        except ValueError as err:
            print(err, file=sys.stderr)
            return 2
        return 0
    import matplotlib

    matplotlib.use("Agg")
    from . import figures

    if args.id not in figures.FIGURES:
        print(f"no recipe for figure {args.id!r}; available: {', '.join(figures.FIGURES)}", file=sys.stderr)
        return 2
    out = args.out or f"fig-{args.id}.png"
    figures.figure(args.id).savefig(out, dpi=120)  # every recipe returns its Figure
    print(out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
