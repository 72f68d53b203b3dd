"""``mrsfd landscape``: R over two swept parameters of a sweep output, drawn."""

from __future__ import annotations

import argparse
from typing import Any

from mrsfd.cli.options import _name_list
from mrsfd.cli.output import _check_outputs, _micro, _raise_unwritten, _write_outputs


def add_parser(commands: Any) -> None:
    la = commands.add_parser(
        "landscape",
        help="draw R over two swept parameters of a sweep output (heat map, contours, optimum)",
        description="Draw R(x, y) of a sweep output as a heat map with contours and the "
        "optimum marked: one panel per value of the other swept parameters, or the worst case "
        "over those named by --worst-case.",
    )
    la.add_argument("sweep", metavar="PATH.parquet", help="the output of 'mrsfd sweep'")
    la.add_argument("--plot", required=True, metavar="FILE", help="the image (.png, .pdf, .svg)")
    la.add_argument("--x", default="T", metavar="NAME", help="the horizontal parameter (T)")
    la.add_argument("--y", default="dT", metavar="NAME", help="the vertical parameter (dT)")
    la.add_argument(
        "--worst-case",
        type=_name_list,
        metavar="NAME[,NAME...]",
        help="draw the largest R over these parameters' values (e.g. psi)",
    )
    la.add_argument(
        "--path", metavar="FILE", help="an optimizer's path to overlay ('mrsfd optimize --json')"
    )
    la.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.outputs import image_format, image_suffixes
    from mrsfd.sweep import plot_landscape, read_sweep
    from mrsfd.sweep.landscape import landscape_table

    _check_outputs(("--plot", args.plot, image_suffixes))
    rows = read_sweep(args.sweep)
    worst = args.worst_case or ()
    table, xc, yc, panels, _ = landscape_table(rows, x=args.x, y=args.y, worst_case=worst)
    fig = plot_landscape(rows, x=args.x, y=args.y, worst_case=worst, path=args.path)
    fmt = image_format(args.plot)
    failed = _write_outputs([("--plot", args.plot, lambda f: fig.savefig(f, dpi=150, format=fmt))])
    um = _micro() + "m"
    finite = table[table["R_um"].notna()]
    what = f"{len(rows)} points" + (f", worst case over {', '.join(worst)}" if worst else "")
    line = f"landscape: {args.plot} (R over {xc}, {yc}; {what}"
    if panels:
        line += f"; one panel per {', '.join(panels)}"
    if len(finite):
        best = finite.loc[finite["R_um"].idxmin()]
        at = ", ".join(f"{c} = {best[c]:g}" for c in (*panels, xc, yc))
        line += f"); lowest R = {best['R_um']:.3f} {um} at {at}"
    else:
        line += "); no successful run"
    print(line)
    _raise_unwritten(failed)
