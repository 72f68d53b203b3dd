"""``mrsfd frequency-response``: settled orbits against constant speed for constant
currents, swept up and down (docs/theory/frequency-response.md)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from mrsfd.cli.options import _config, _float_list, _speed_grid
from mrsfd.cli.output import _check_outputs, _raise_unwritten, _write_outputs


def add_parser(commands: Any) -> None:
    fr = commands.add_parser(
        "frequency-response",
        help="the settled response against constant speed for constant currents, swept up "
        "and down (docs/theory/frequency-response.md)",
        description="The nonlinear frequency response: for each constant current, the settled "
        "synchronous orbit at each constant speed, by continuation in speed swept up and "
        "down, with its stability (Floquet multipliers). Defaults: the article's rotor, "
        "currents 0,0.25,0.5,0.75,1 A, speeds 150:250:101 rad/s.",
    )
    fr.add_argument("--config", metavar="FILE", help="TOML configuration (the model)")
    fr.add_argument(
        "--currents", type=_float_list, metavar="A[,A...]", help="constant currents (0,...,1)"
    )
    fr.add_argument(
        "--speeds", type=_speed_grid, metavar="START:STOP:N", help="speeds, rad/s (150:250:101)"
    )
    fr.add_argument("--json", action="store_true", help="print one JSON object")
    fr.add_argument("--csv", metavar="FILE", help="write one row per orbit as CSV")
    fr.add_argument("--plot", metavar="FILE", help="write the response curves as an image")
    fr.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    import numpy as np

    from mrsfd.errors import Interrupted
    from mrsfd.outputs import CSV, image_format, image_suffixes
    from mrsfd.response import DEFAULT_CURRENTS_A, frequency_response

    _check_outputs(("--csv", args.csv, CSV), ("--plot", args.plot, image_suffixes))
    config = _config(args)
    currents = DEFAULT_CURRENTS_A if args.currents is None else tuple(args.currents)
    start, stop, n = args.speeds if args.speeds is not None else (150.0, 250.0, 101)
    o = config.options
    try:
        response = frequency_response(
            config.model,
            currents,
            np.linspace(start, stop, n),
            rtol=o.rtol,
            atol=o.atol,
            arc_points=o.arc_points,
            edge_points=o.edge_points,
        )
    except Interrupted as exc:
        done = exc.partial
        if done is not None and args.json:
            print(json.dumps({**done.to_dict(), "interrupted": True}))
        raise
    writes = []
    if args.csv:
        writes.append(("--csv", args.csv, lambda f: response.to_dataframe().to_csv(f, index=False)))
    if args.plot:
        fmt = image_format(args.plot)
        writes.append(("--plot", args.plot, lambda f: _write_response_plot(response, f, fmt)))
    failed = _write_outputs(writes)
    if args.json:
        print(json.dumps(response.to_dict()))
    else:
        print(_human_response(response))
    _raise_unwritten(failed)


def _write_response_plot(response: Any, path: str, fmt: str = "png") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0), layout="constrained")
    try:
        response.plot(ax)
        fig.savefig(path, dpi=150, format=fmt)
    finally:
        plt.close(fig)


def _human_response(response: Any) -> str:
    lines = []
    for c in response.curves:
        if len(c.speeds_rad_s) == 0:
            peak = "no orbit"
        else:
            k = int(c.max_radial_displacement_um.argmax())
            peak = f"peak {c.max_radial_displacement_um[k]:.1f} um at {c.speeds_rad_s[k]:.1f} rad/s"
        notes = []
        if c.jumped.any():
            notes.append("jumps at " + ", ".join(f"{w:g}" for w in c.speeds_rad_s[c.jumped]))
        if (~c.stable).any():
            notes.append(f"{int((~c.stable).sum())} unstable")
        if c.gaps:
            notes.append(f"{len(c.gaps)} speeds without a settled orbit")
        if c.stop_reason:
            notes.append(c.stop_reason)
        extra = f" ({'; '.join(notes)})" if notes else ""
        lines.append(f"{c.current_a:g} A {c.direction:>4}: {peak}{extra}")
    w = response.crossing_speed_rad_s
    first_two = ", ".join(f"{i:g} A" for i in response.currents_a[:2])
    lines.append(
        f"crossing of {first_two}: "
        + ("none between the critical speeds" if w is None else f"{w:.2f} rad/s")
    )
    lines.append(f"wall time {response.wall_time_s:.2f} s")
    return "\n".join(lines)
