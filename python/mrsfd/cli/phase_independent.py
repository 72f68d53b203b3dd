"""``mrsfd phase-independent``: the reference quantities of one phase's optimum applied to
another phase (docs/theory/phase-independent.md)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from mrsfd.cli.options import UsageError, _finite_float, _optimizer_inputs
from mrsfd.cli.output import _human_sweep, _micro
from mrsfd.cli.progress import _progress


def add_parser(commands: Any) -> None:
    ind = commands.add_parser(
        "phase-independent",
        help="the phase-independent control, demonstrated on another phase "
        "(docs/theory/phase-independent.md)",
        description="Record the reference quantities (disc y, z at the start of the "
        "acceleration, the trigger speed, dT) of the reference phase's optimum and apply them "
        "to another phase. Without --reference-psi the phases 0, 60, ..., 300 deg are optimized "
        "and the best is the reference.",
    )
    ind.add_argument("--config", metavar="FILE", help="TOML configuration (model and speed)")
    ind.add_argument("--reference-psi", type=_finite_float, metavar="DEG", help="reference phase")
    ind.add_argument(
        "--check-psi", type=_finite_float, default=90.0, metavar="DEG", help="checked phase (90)"
    )
    ind.add_argument("--run-down", action="store_true", help="the run-down with a current rise")
    ind.add_argument("--json", action="store_true", help="print one JSON object")
    ind.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.phase import phase_independent
    from mrsfd.schedules import CosineRamp

    inputs = _optimizer_inputs(args)
    speed = inputs["speed"]
    if not isinstance(speed, CosineRamp):
        raise UsageError(
            f"phase-independent needs a cosine_ramp [speed], but the configuration has a "
            f"{speed.kind} speed"
        )
    total = 1 if args.reference_psi is not None else 6
    with _progress(not args.json, "optimizing the reference", total):
        result = phase_independent(
            inputs["model"],
            reference_psi_deg=args.reference_psi,
            check_psi_deg=args.check_psi,
            speed=speed,
            run_down=inputs["run_down"],
            options=inputs["options"],
        )
    if args.json:
        print(json.dumps(result.to_json_dict()))
        return
    um = _micro() + "m"
    lines = []
    if result.sweep is not None:
        lines += [_human_sweep(result.sweep), ""]
    lines += [
        f"reference: psi = {result.reference_psi_deg:g} deg, optimum T = "
        f"{result.reference_T_s:.4f} s, dT = {result.dT_s:.4f} s",
        f"  disc at the start of the acceleration: y = {result.reference_y_um:.3f} {um}, "
        f"z = {result.reference_z_um:.3f} {um}",
        f"  trigger speed (current ramp starts): {result.trigger_speed_rad_s:.4f} rad/s",
        f"  peak R = {result.reference_R_um:.3f} {um}",
        f"check: psi = {result.check_psi_deg:g} deg, acceleration starts at "
        f"{result.check_start_time_s:.6f} s (disc passes (y, z), miss "
        f"{result.passage_miss_um:.2g} {um}), current ramp at {result.check_ramp_start_s:.6f} s",
        f"  peak R = {result.check_R_um:.3f} {um} "
        f"(relative difference {result.relative_difference:.2e})",
    ]
    print("\n".join(lines))
