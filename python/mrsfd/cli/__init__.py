"""The ``mrsfd`` command.

    mrsfd simulate [--config FILE] [--psi DEG] [--current AMPS]
                   [--drop-start S --drop-duration S] [--run-down]
                   [--rise-start S --rise-duration S] [--t-end S]
                   [--json] [--csv FILE] [--plot FILE]
    mrsfd optimize [--config FILE] [--psi DEG[,DEG...]] [--method evolution|nelder-mead|direct]
                   [--start T,DT] [--step S] [--tol S] [--run-down] [--json]
                   [--robust psi=DEG,DEG,... [--robust t_a=START:STOP:N]]
    mrsfd phase-independent [--config FILE] [--reference-psi DEG] [--check-psi DEG] [--json]
    mrsfd critical-speeds [--config FILE] [--json]
    mrsfd frequency-response [--config FILE] [--currents A,A,...] [--speeds START:STOP:N]
                   [--json] [--csv FILE] [--plot FILE]
    mrsfd reproduce [--config FILE] [--out DIR] [--force] [--quick] [--html] [--formats png,pdf]
    mrsfd sweep [STUDY.toml] [--config FILE] [--param NAME=VALUES]... [--design grid|random|lhs]
                [--samples N] [--seed S] --out PATH.parquet
                [--scheduler ADDRESS | --dask-local N] [--chunk-size N] [--json]
    mrsfd landscape PATH.parquet --plot FILE [--x NAME --y NAME] [--worst-case NAME]
                [--path OPTIMIZE.json]
    mrsfd design [--family linear|pwl|pchip|speed|feedback] [--knots N] [--objective window|run]
                [--energy-weight W] [--robust psi=...] [--robust t_a=...] [--robust e_T=...]
                [--method evolution|nelder-mead|direct|cma] [--coil-time-constant S]
                [--max-rate A_PER_S] [--max-evaluations N] [--config FILE] [--json]
                [--plot FILE] [--save FILE.toml]
    mrsfd config show

Every error is one line ``mrsfd: error: ...`` on stderr: exit code 2 for bad usage or input
(flags, configuration, values out of range), 1 for a run that failed (contact, solver, files).
Ctrl-C stops any command within a fraction of a second with the one line ``mrsfd: interrupted``
and exit code 130; what was finished (the phases of ``optimize``) is printed first. A result
outside the model's range is printed with one line ``mrsfd: warning: ...``.

Only the standard library is imported at the top: NumPy, pandas and the core load inside
``main``, where Ctrl-C is handled, so an interrupt during start-up never prints a traceback.

One module per command (its flags in ``add_parser``, its work in ``run``), assembled in
``app``; ``options``, ``output`` and ``progress`` are what the commands share.
"""

from __future__ import annotations

from mrsfd.cli.sigint import _DeferredSigint

# The rest of the package's imports run under the deferral (closed right after them).
_START_UP = _DeferredSigint().__enter__()

from mrsfd.cli.app import build_parser, main  # noqa: E402 (after the handler, on purpose)

_START_UP.__exit__(None, None, None)  # the package's imports are done: Ctrl-C raises again

__all__ = ["build_parser", "main"]
