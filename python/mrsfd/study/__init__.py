"""The article's whole study in one call: ``mrsfd.reproduce`` (``mrsfd reproduce``).

For the model of a configuration (default: the article's rotor) it runs, step by step: the
linear critical speeds, Table 1 (the evolution search), the run-ups at constant 0 A and 1 A,
with the sudden switch-off and with the optimized drop, a map of R(T, ΔT) under the search,
Table 2 (every phase), the phase-independent control, the run-down, the nonlinear frequency
response, the waterfalls, and, for the article's case, the comparison with the article's
numbers. Each step's CSV files and figures are written as soon as it is done, with
``results.json``; ``report.md`` (and ``report.html``) at the end::

    import mrsfd

    study = mrsfd.reproduce(out_dir="mrsfd-report", quick=True)
    print(study.headline)        # R at 1 A, after the sudden switch-off, at the optimum (μm)

Progress is reported as events to ``on_event`` (the command line draws them); the study never
prints. Ctrl-C stops it within a step of the core and raises :class:`mrsfd.Interrupted` whose
``partial`` is the study so far; what was written stays written.
"""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mrsfd.config import Config, load_config
from mrsfd.errors import Interrupted, InvalidInputError, _of_type
from mrsfd.phase import ramp_speed
from mrsfd.study import article, report, steps
from mrsfd.study.output import FORMATS, FolderInUseError, OutputFolder, Stopped
from mrsfd.study.steps import RunDown, StudySettings
from mrsfd.study.waterfall import Waterfall, waterfall
from mrsfd.study.writer import BackgroundWriter

if TYPE_CHECKING:
    import pandas as pd

    from mrsfd.linear import CriticalSpeeds
    from mrsfd.optimization import OptimizationResult
    from mrsfd.phase import PhaseIndependentResult, PhaseSweep
    from mrsfd.results import SimulationResult
    from mrsfd.study.steps import ContourMap

__all__ = [
    "FolderInUseError",
    "StepRecord",
    "StudyEvent",
    "StudyResult",
    "StudySettings",
    "reproduce",
]


@dataclass(frozen=True)
class StudyEvent:
    """A step of the study started or finished (``on_event`` gets one of each per step)."""

    #: The step's name (``"table1"``, ``"frequency_response"``, ...) and what it does.
    step: str
    title: str
    #: ``"started"`` or ``"finished"``.
    kind: str
    #: Its position in the study (1-based) and the number of steps.
    index: int
    total: int
    #: The step's wall time (finished events; 0 otherwise).
    wall_time_s: float = 0.0


@dataclass(frozen=True)
class StepRecord:
    """A finished step and its wall times: computing, and writing its files."""

    step: str
    title: str
    compute_s: float
    write_s: float

    @property
    def wall_time_s(self) -> float:
        return self.compute_s + self.write_s

    def to_dict(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "title": self.title,
            "compute_s": self.compute_s,
            "write_s": self.write_s,
            "wall_time_s": self.wall_time_s,
        }


@dataclass(eq=False)
class StudyResult:
    """The study: its inputs, each step's results (None until the step is done), the files."""

    config: Config
    settings: StudySettings
    out_dir: Path
    #: Whether the configuration is the article's case (and the comparison is made).
    article: bool
    steps: list[StepRecord] = field(default_factory=list)
    #: Every file written, relative to ``out_dir``.
    files: list[str] = field(default_factory=list)
    complete: bool = False
    wall_time_s: float = 0.0

    speeds: CriticalSpeeds | None = None
    #: Table 1: the evolution search for ψ.
    search: OptimizationResult | None = None
    #: The run-ups: ``constant_0A``, ``constant_1A``, ``switch_off``, ``optimized_drop``.
    runs: dict[str, SimulationResult] | None = None
    contour: ContourMap | None = None
    #: Table 2: the optimum for each phase.
    sweep: PhaseSweep | None = None
    phase: PhaseIndependentResult | None = None
    run_down: RunDown | None = None
    #: The frequency response (``mrsfd.frequency_response``'s result).
    response: Any = None
    waterfalls: dict[str, Waterfall] | None = None
    #: The article's numbers beside the model's (the article's case only).
    comparison: pd.DataFrame | None = None

    @property
    def report_path(self) -> Path:
        return self.out_dir / report.REPORT_MD

    @property
    def headline(self) -> dict[str, float | None]:
        """R (μm) at a constant 1 A, after the sudden switch-off and at the optimum, and how
        much lower the optimum is than the switch-off (%); None until computed."""

        def r_um(name: str) -> float | None:
            if self.runs is None:
                return None
            return self.runs[name].max_radial_displacement_m * 1e6

        optimum = None if self.search is None else self.search.R_um
        switch_off = r_um("switch_off")
        reduction = None
        if optimum is not None and switch_off is not None:
            reduction = steps.reduction_percent(optimum, switch_off)
        return {
            "R_constant_1A_um": r_um("constant_1A"),
            "R_switch_off_um": switch_off,
            "R_optimum_um": optimum,
            "reduction_percent": reduction,
        }


@dataclass(frozen=True)
class _Step:
    name: str
    title: str
    #: The attribute of StudyResult the step fills, and how.
    attribute: str
    compute: Callable[[StudyResult], Any]


def _comparison(study: StudyResult) -> pd.DataFrame:
    runs, search, s = study.runs, study.search, study.settings
    return article.compare(
        {
            "critical_speed_free_rad_s": study.speeds.free_rad_s,
            "critical_speed_locked_rad_s": study.speeds.locked_rad_s,
            "switch_off_speed_rad_s": ramp_speed(study.config.speed, s.switch_off_s),
            "R_constant_1A_um": runs["constant_1A"].max_radial_displacement_m * 1e6,
            "R_constant_0A_um": runs["constant_0A"].max_radial_displacement_m * 1e6,
            "table1_start_T_s": s.start_s[0],
            "table1_start_dT_s": s.start_s[1],
            "table1_edge_s": s.edges_s[0],
            "table1_optimum_T_s": search.T_s,
            "table1_optimum_dT_s": search.dT_s,
            "reduction_percent": study.headline["reduction_percent"],
            "phase_check_difference_um": study.phase.check_R_um - study.phase.reference_R_um,
        }
    )


def _waterfalls(study: StudyResult) -> dict[str, Waterfall]:
    s = study.settings
    return {
        name: waterfall(
            study.runs[name],
            sample_rate_hz=s.waterfall_sample_rate_hz,
            window_s=s.waterfall_window_s,
            hop_s=s.waterfall_hop_s,
            max_frequency_hz=s.waterfall_max_frequency_hz,
        )
        for name in ("constant_0A", "constant_1A", "optimized_drop")
    }


def _plan(study: StudyResult) -> list[_Step]:
    c, s = study.config, study.settings
    n = s.contour_points
    phases = ", ".join(f"{p:g}" for p in s.phases_deg)
    plan = [
        _Step(
            "critical_speeds", "Linear critical speeds", "speeds", lambda r: steps.linear_speeds(c)
        ),
        _Step(
            "table1",
            f"Table 1: evolution search, ψ = {s.psi_deg:g}°",
            "search",
            lambda r: steps.evolution_search(c, s),
        ),
        _Step(
            "run_up",
            "Run-ups: 0 A, 1 A, sudden switch-off, optimized drop",
            "runs",
            lambda r: steps.run_up(c, s, r.search),
        ),
        _Step(
            "contour",
            f"Map of R(T, ΔT), {n} × {n} points",
            "contour",
            lambda r: steps.contour_map(c, s, r.search),
        ),
        _Step(
            "table2",
            f"Table 2: optimum for ψ = {phases}°",
            "sweep",
            lambda r: steps.phase_sweep(c, s),
        ),
        _Step(
            "phase_independent",
            f"Phase-independent control, checked on ψ = {s.check_psi_deg:g}°",
            "phase",
            lambda r: steps.phase_check(c, s, r.sweep),
        ),
        _Step(
            "run_down",
            "Run-down: 0 A, 1 A, optimized rise",
            "run_down",
            lambda r: steps.run_down(c, s),
        ),
        _Step(
            "frequency_response",
            f"Frequency response: {len(s.response_currents_a)} currents × "
            f"{len(s.response_speeds_rad_s)} speeds, up and down",
            "response",
            lambda r: steps.response(c, s),
        ),
        _Step("waterfall", "Waterfalls: 0 A, 1 A, optimized drop", "waterfalls", _waterfalls),
    ]
    if study.article:
        plan.append(_Step("comparison", "Comparison with the article", "comparison", _comparison))
    return plan


def _check_formats(formats: Sequence[str]) -> tuple[str, ...]:
    if isinstance(formats, str):
        formats = [f for f in formats.split(",") if f.strip()]
    chosen: list[str] = []
    for f in formats:
        name = str(f).strip().lower()
        if name not in FORMATS:
            raise InvalidInputError(
                f"invalid formats: {f!r} (allowed: a list of {', '.join(FORMATS)})"
            )
        if name not in chosen:
            chosen.append(name)
    if not chosen:
        raise InvalidInputError(f"invalid formats: none given (allowed: {', '.join(FORMATS)})")
    return tuple(chosen)


def _load(config: Config | str | os.PathLike[str] | None) -> Config:
    if config is None:
        return Config.article()
    if isinstance(config, (str, os.PathLike)):
        return load_config(config)
    return _of_type("config", config, Config)


def reproduce(
    config: Config | str | os.PathLike[str] | None = None,
    *,
    out_dir: str | os.PathLike[str] = "mrsfd-report",
    quick: bool = False,
    html: bool = False,
    formats: Sequence[str] = ("png", "pdf"),
    on_event: Callable[[StudyEvent], None] | None = None,
    force: bool = False,
) -> StudyResult:
    """Run the article's study for ``config`` and write it into ``out_dir``.

    Parameters
    ----------
    config
        A ``Config``, the path of a TOML configuration, or None for the article's. Its model,
        speed (a 1 − cos run-up) and simulation options are used; its phase is the phase of
        Table 1 and of the run cases. The comparison with the article is made when the model,
        the speed and the phase are the article's.
    out_dir
        The folder to write into: new, empty or an earlier study's, whose files (those its
        ``manifest.json`` lists) that this study does not write again are removed once it is
        complete (an interrupted or failed study removes none); a folder with other files in
        it is refused (``FolderInUseError``, an ``InvalidInputError``) before anything is
        computed.
    quick
        The coarse study: Table 2 for the configuration's phase only, 26 speeds in the
        frequency response instead of 101, an 11 × 11 map of R(T, ΔT) instead of 25 × 25.
    html
        Also write ``report.html``, self-contained (figures embedded, no network).
    formats
        The figure formats, from ``"png"``, ``"pdf"``, ``"svg"``.
    on_event
        Called with a :class:`StudyEvent` when each step starts and finishes.
    force
        Write into a folder that holds other files too: the earlier study's files are removed
        as always, the others stay (replaced where the study writes a file of the same name).

    Returns
    -------
    StudyResult
        Every step's results, the wall times, the files written (``report_path``,
        ``headline``).

    Raises
    ------
    Interrupted
        Ctrl-C; ``partial`` is the study so far (``complete`` False), whose files, with
        ``results.json`` and the report of the finished steps, are written.
    """
    config = _load(config)
    chosen = _check_formats(formats)
    settings = StudySettings.for_config(config, quick=bool(quick))
    out = OutputFolder(out_dir, chosen, bool(html), force=bool(force))
    out.prepare()
    study = StudyResult(
        config=config,
        settings=settings,
        out_dir=out.root,
        article=steps.is_article(config),
        files=out.files,
    )
    plan = _plan(study)
    emit = on_event if on_event is not None else (lambda event: None)
    total = len(plan) + 1  # the steps, then the report
    started = time.perf_counter()
    writer = BackgroundWriter(out)
    current: _Step | None = None
    try:
        for index, step in enumerate(plan, start=1):
            current = step
            emit(StudyEvent(step.name, step.title, "started", index, total))
            t0 = time.perf_counter()
            setattr(study, step.attribute, step.compute(study))
            compute_s = time.perf_counter() - t0
            writer.submit(functools.partial(_write_step, study, out, step, compute_s, started))
            emit(StudyEvent(step.name, step.title, "finished", index, total, compute_s))
        current = _Step("report", "Files and report", "", lambda r: None)
        emit(StudyEvent(current.name, current.title, "started", total, total))
        t0 = time.perf_counter()
        writer.wait()
        study.complete = True
        study.wall_time_s = time.perf_counter() - started
        report.write_report(study, out)
        study.wall_time_s = time.perf_counter() - started
        report.write_results(study, out)
        out.finish()  # complete: the earlier study's files not written again go now
        emit(
            StudyEvent(
                current.name, current.title, "finished", total, total, time.perf_counter() - t0
            )
        )
    except KeyboardInterrupt:
        writer.stop()
        # Only the steps whose files are all written appear in the report.
        written = {record.step for record in study.steps}
        for step in plan:
            if step.name not in written:
                setattr(study, step.attribute, None)
        study.wall_time_s = time.perf_counter() - started
        report.write_report(study, out)
        report.write_results(study, out)
        where = f" during '{current.title}'" if current is not None else ""
        error = Interrupted(
            f"interrupted{where}: {len(written)} of {len(plan)} steps written to {out.root}"
        )
        error.partial = study
        raise error from None
    except BaseException:
        writer.stop()
        raise
    return study


def _write_step(
    study: StudyResult, out: OutputFolder, step: _Step, compute_s: float, started: float
) -> None:
    """A step's files, then results.json with it (on the writer's thread)."""
    t0 = time.perf_counter()
    try:
        report.WRITERS[step.name](study, out)
    except Stopped:
        return
    study.steps.append(StepRecord(step.name, step.title, compute_s, time.perf_counter() - t0))
    study.wall_time_s = time.perf_counter() - started
    try:
        report.write_results(study, out)
    except Stopped:
        pass
