"""``mrsfd critical-speeds``: the linear critical speeds, dampers free and locked."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from mrsfd.cli.options import _config


def add_parser(commands: Any) -> None:
    crit = commands.add_parser(
        "critical-speeds",
        help="the linear critical speeds with the dampers free and locked",
        description="The linear critical speeds (docs/theory/rotor.md section 7): dampers free "
        "(springs only) and locked.",
    )
    crit.add_argument("--config", metavar="FILE", help="TOML configuration")
    crit.add_argument("--json", action="store_true", help="print one JSON object")
    crit.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.linear import critical_speeds

    config = _config(args)
    speeds = critical_speeds(config.model)
    if args.json:
        print(json.dumps(speeds.to_dict()))
        return
    rpm = 60.0 / (2.0 * math.pi)
    print(
        f"dampers free (cage springs only): {speeds.free_rad_s:.1f} rad/s "
        f"({speeds.free_rad_s * rpm:.0f} rpm)"
    )
    print(
        f"dampers locked (journal held):    {speeds.locked_rad_s:.1f} rad/s "
        f"({speeds.locked_rad_s * rpm:.0f} rpm)"
    )
