"""Result files (checked before any work, written atomically after it) and the pieces of
human-readable output that several commands print."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Sequence
from typing import Any

from mrsfd.cli.options import OutputError


def _check_outputs(*outputs: tuple[str, str | None, Any]) -> None:
    """Every output path (flag, path, suffixes) checked before any work: the folder exists and
    takes a file, the suffix is a format we write (``mrsfd.outputs``; exit 1 if not)."""
    from mrsfd.outputs import check_outputs

    check_outputs(*outputs)


def _write_outputs(writes: Sequence[tuple[str, str, Callable[[str], object]]]) -> list[str]:
    """Write each (flag, path, write(name)) atomically; the messages of those that failed."""
    from mrsfd.outputs import write_outputs

    return write_outputs(writes)


def _raise_unwritten(failed: Sequence[str]) -> None:
    """After the result is printed: name each output that could not be written (exit 1)."""
    if failed:
        raise OutputError("; ".join(failed) + " (the result is printed above)")


def _write_text(path: str, text: str) -> None:
    with open(path, "w", encoding="utf-8") as out:
        out.write(text)


def _micro() -> str:
    """μ where the terminal can print it, u elsewhere."""
    try:
        "μ".encode(sys.stdout.encoding or "ascii")
    except (UnicodeEncodeError, LookupError):
        return "u"
    return "μ"


def _r(value: float) -> str:
    return f"{value:9.3f}" if math.isfinite(value) else "   failed"


def _human_sweep(sweep: Any) -> str:
    um = _micro() + "m"
    lines = [
        f"{'psi (deg)':>9} {'T (s)':>8} {'dT (s)':>8} {'R (' + um + ')':>10} "
        f"{'evals':>6} {'wall (s)':>9}"
    ]
    for r in sweep.results:
        lines.append(
            f"{r.psi_deg:9g} {r.T_s:8.4f} {r.dT_s:8.4f} {_r(r.R_um):>10} {r.evaluations:6d} "
            f"{r.wall_time_s:9.2f}"
        )
    lines.append(f"best: psi = {sweep.best.psi_deg:g} deg, R = {sweep.best.R_um:.3f} {um}")
    return "\n".join(line.rstrip() for line in lines)
