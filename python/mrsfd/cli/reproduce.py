"""``mrsfd reproduce``: the article's whole study, written as a report."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from mrsfd.cli.options import OutputError, UsageError, _config, _name_list
from mrsfd.cli.output import _micro
from mrsfd.cli.progress import _StudyProgress


def add_parser(commands: Any) -> None:
    rep = commands.add_parser(
        "reproduce",
        help="the article's whole study, written as a report (figures, tables, CSV, JSON)",
        description="Run the article's study for the model of the configuration (default: the "
        "article's rotor): the run-ups at 0 A and 1 A, the sudden switch-off and the optimized "
        "drop, Table 1 over a map of R(T, dT), Table 2, the phase-independent control, the "
        "run-down, the frequency response, waterfalls and, for the article's rotor, the "
        "comparison with the article. Writes report.md, results.json, figures/, tables/ and "
        "histories/ into DIR.",
    )
    rep.add_argument("--config", metavar="FILE", help="TOML configuration (model, speed, options)")
    rep.add_argument(
        "--out",
        metavar="DIR",
        default="mrsfd-report",
        help="output folder (mrsfd-report): new, empty or an earlier study's, whose files are "
        "replaced once the new study is complete",
    )
    rep.add_argument(
        "--force",
        action="store_true",
        help="write into a folder that holds other files too (they stay, unless the study "
        "writes one of the same name)",
    )
    rep.add_argument(
        "--quick",
        action="store_true",
        help="the coarse study: one phase for Table 2, 26 speeds, an 11 x 11 map",
    )
    rep.add_argument("--html", action="store_true", help="also write a self-contained report.html")
    rep.add_argument(
        "--formats",
        type=_name_list,
        default=["png", "pdf"],
        metavar="FMT[,FMT...]",
        help="figure formats: png, pdf, svg (png,pdf)",
    )
    rep.set_defaults(run=run)


def run(args: argparse.Namespace) -> None:
    from mrsfd.study import FolderInUseError, reproduce

    if not args.out.strip():  # '' would be the current folder
        raise UsageError("--out is empty: give the report's folder, e.g. --out mrsfd-report")
    config = _config(args)
    try:
        with _StudyProgress(sys.stdout.isatty()) as progress:
            study = reproduce(
                config,
                out_dir=args.out,
                quick=args.quick,
                html=args.html,
                formats=args.formats,
                on_event=progress.event,
                force=args.force,
            )
    except FolderInUseError as exc:
        raise UsageError(
            f"--out {exc.folder}: {exc.reason()}; choose a new or empty folder, or add --force "
            f"to write into it"
        ) from None
    except OSError as exc:
        where = exc.filename or args.out
        raise OutputError(f"cannot write the report to {where}: {exc.strerror or exc}") from None
    um = _micro() + "m"
    h, s = study.headline, study.settings
    report = study.report_path
    print(f"report: {report}" + (f" and {report.with_suffix('.html')}" if args.html else ""))
    print(
        f"R (psi = {s.psi_deg:g} deg): constant 1 A {h['R_constant_1A_um']:.3f} {um}; "
        f"sudden switch-off at {s.switch_off_s:g} s {h['R_switch_off_um']:.3f} {um}; "
        f"optimum (T = {study.search.T_s:.4f} s, dT = {study.search.dT_s:.4f} s) "
        f"{h['R_optimum_um']:.3f} {um}, {h['reduction_percent']:.1f} % below the switch-off"
    )
