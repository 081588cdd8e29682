"""The ``rlbook`` command: list and show problems, draw a thesis figure.

    rlbook problems            the problem library, one line each
    rlbook show sutton-cliff   a problem's map, ready to copy into GridWorld.from_text
    rlbook figure 2.8          draw a thesis figure (the same recipe the chapter uses) to a PNG
"""

from __future__ import annotations

import argparse
import sys


def _figures() -> dict:
    """Figure id ("2.8") -> recipe, from the functions named fig_<chapter>_<number>... in figures.py."""
    from . import figures

    registry = dict(getattr(figures, "FIGURES", {}))
    for name in dir(figures):
        if name.startswith("fig_") and callable(getattr(figures, name)):
            parts = name[4:].split("_")
            registry.setdefault(".".join(parts[:2]), getattr(figures, name))
    return registry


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
    registry = _figures()
    if args.id not in registry:
        print(f"no recipe for figure {args.id!r}; available: {', '.join(sorted(registry))}", file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    result = registry[args.id]()
    figure = getattr(result, "figure", None) or (result if hasattr(result, "savefig") else None)
    if figure is None:
        import matplotlib.pyplot as plt

        figure = plt.gcf()
    out = args.out or f"fig-{args.id}.png"
    figure.savefig(out, dpi=120)
    print(out)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
