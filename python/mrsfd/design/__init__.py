"""Current schedules beyond the article's linear drop: designed, robust, drivable (docs/design.md).

``design`` searches a family of current schedules (``families``) for the least value of an
objective (``objective``: the peak over the window or the whole run, an energy penalty, the
worst case over a robust set) with one of several optimizers (``optimizers``), every value from
the core's parallel batch, and compares the result with the article's optimum on the same
footing::

    >>> import mrsfd.design
    >>> best = mrsfd.design.design(family="pwl", knots=1, method="nelder-mead",
    ...                            max_evaluations=6)                 # doctest: +SKIP
    >>> best.R_um <= best.article.R_um + 1e-6                         # doctest: +SKIP
    True
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pandas as pd

from mrsfd.batch import run_batch
from mrsfd.config import Config
from mrsfd.design.families import (
    ARTICLE_OPTIMUM,
    ARTICLE_START,
    FAMILIES,
    Family,
    KnotFamily,
    LinearFamily,
    make_family,
)
from mrsfd.design.objective import (
    OBJECTIVES,
    Case,
    DesignObjective,
    DesignProgress,
    coil_model,
    parse_robust,
    robust_cases,
)
from mrsfd.design.optimizers import METHODS, SearchResult, evaluations_to_reach, minimize
from mrsfd.design.quasi_static import quasi_static_knots, quasi_static_speed_schedule
from mrsfd.design.result import DesignResult, ScheduleReport
from mrsfd.errors import Interrupted, _invalid, _of_type
from mrsfd.schedules import CurrentSchedule, LinearCurrentRamp

__all__ = [
    "FAMILIES",
    "METHODS",
    "OBJECTIVES",
    "DesignProgress",
    "DesignResult",
    "ScheduleReport",
    "SearchResult",
    "design",
    "evaluate_schedule",
    "evaluations_to_reach",
    "make_family",
    "minimize",
    "parse_robust",
    "quasi_static_knots",
    "quasi_static_speed_schedule",
]


def design(
    family: str = "pwl",
    *,
    knots: int = 3,
    objective: str = "window",
    energy_weight: float = 0.0,
    robust: Mapping[str, Sequence[float]] | None = None,
    method: str = "cma",
    coil_time_constant_s: float | None = None,
    max_rate_a_per_s: float | None = None,
    max_evaluations: int = 200,
    config: Config | None = None,
    start: Sequence[float] | np.ndarray | CurrentSchedule | None = None,
    seed: int = 0,
    max_current_a: float = 1.0,
    measured: str = "disc",
    sample_period_s: float = 1e-3,
    article: str = "evaluate",
    quasi_static_speeds: Sequence[float] | np.ndarray | None = None,
    on_progress: Callable[[DesignProgress], None] | None = None,
) -> DesignResult:
    """The best current schedule of a family for an objective (docs/design.md).

    Parameters
    ----------
    family
        ``"linear"`` (T, ΔT), ``"pwl"`` (N knots in time), ``"pchip"`` (monotone cubic through
        N knots), ``"speed"`` (I(ω), N knots in speed) or ``"feedback"`` (a switch on the
        measured amplitude with hysteresis and a ramp).
    knots
        N, the free knots after the current leaves its initial 1 A (pwl, pchip, speed): 2N + 1
        parameters with the departure.
    objective, energy_weight
        ``"window"`` (the peak over the acceleration, the article's) or ``"run"`` (over the whole
        run to t_end), plus ``energy_weight`` μm per A² s times ∫ I² dt.
    robust
        The worst case over every combination of ``psi_deg``, ``t_a_s`` (the cosine ramp's
        duration) and ``e_T_m`` (the unbalance eccentricity); None is the configuration's case.
    method
        ``"evolution"``, ``"nelder-mead"``, ``"direct"`` or ``"cma"`` (``optimizers``).
    coil_time_constant_s
        τ_coil, the lag of the actual current behind the commanded one; None keeps the
        configuration's (0, the ideal coil, for the article's).
    max_rate_a_per_s
        A bound on |dI/dt| kept by construction (the knot families stretch their gaps, the
        feedback law slows its ramp; the linear family refuses it); None: none.
    max_evaluations, seed
        The budget of candidates (each one run per case) and CMA-ES's seed.
    config
        The rotor, speed (a run-up cosine ramp) and options; None is the article's, ψ = 240°.
    start
        The first candidate: the parameter vector, or a schedule of the family's kind; None is
        the family's default (the article's optimum drop through the knots; for ``speed`` the
        quasi-static I*(ω) of the frequency response, reduced to N knots).
    max_current_a, measured, sample_period_s
        I_max of the knots; the feedback's measured amplitude (``"disc"`` or ``"journal"``) and
        sampling period.
    article
        ``"evaluate"``: the article's optimum drop (10.4875 s, 0.6125 s) evaluated on the same
        footing; ``"optimize"``: the linear drop optimized by the same method and budget.
    quasi_static_speeds
        The speeds of the frequency response behind the speed family's default start.
    on_progress
        Called with a ``DesignProgress`` after each batch of the search.

    Ctrl-C raises :class:`mrsfd.Interrupted` whose ``partial`` is the result of the search so
    far (``termination`` "cancelled"; its reports then hold only what had been computed).
    """
    started = time.perf_counter()
    if method not in METHODS:
        raise _invalid("method", method, "one of " + ", ".join(METHODS))
    if article not in ("evaluate", "optimize"):
        raise _invalid("article", article, '"evaluate" or "optimize"')
    config = Config.article() if config is None else _of_type("config", config, Config)
    config = coil_model(config, coil_time_constant_s)
    cases = robust_cases(robust, config)
    durations = [c.t_a_s for c in cases if c.t_a_s is not None]
    fam = make_family(
        family,
        config.speed,
        knots=knots,
        max_current_a=max_current_a,
        max_rate_a_per_s=max_rate_a_per_s,
        measured=measured,
        sample_period_s=sample_period_s,
        shortest_duration_s=min(durations) if durations else None,
    )
    goal = DesignObjective(
        fam,
        config,
        objective=objective,
        energy_weight=energy_weight,
        cases=cases,
        on_progress=on_progress,
    )
    quasi = None
    if start is None and family == "speed":
        assert isinstance(fam, KnotFamily)
        w, i = quasi_static_knots(
            config, speeds=quasi_static_speeds, knots=fam.knots, initial_a=fam.initial_a
        )
        x0 = fam.from_knots(w, i)
        quasi = fam.schedule(x0)
    elif start is None:
        x0 = fam.start()
    elif isinstance(start, CurrentSchedule):
        x0 = fam.from_schedule(start)
    else:
        x0 = fam.check(start)
    fam.schedule(x0)  # a kind this build lacks fails here, before any run
    settings = {
        "family": {"name": fam.name, **fam.settings(), "parameters": list(fam.names)},
        "box": {"lower": fam.lower.tolist(), "upper": fam.upper.tolist()},
        "objective": goal.settings(),
        "search": {
            "method": method,
            "max_evaluations": max_evaluations,
            "seed": seed,
            "start": x0.tolist(),
        },
        "coil_time_constant_s": _coil_tau(config),
    }

    try:
        search = minimize(
            method,
            goal,
            x0,
            fam.lower,
            fam.upper,
            names=fam.names,
            max_evaluations=max_evaluations,
            seed=seed,
        )
    except Interrupted as exc:
        partial = getattr(exc, "partial", None)
        if isinstance(partial, SearchResult):
            exc.partial = _partial(fam, partial, goal, config, method, settings, started)
        raise

    best_schedule = fam.schedule(search.x)
    nominal = _nominal(config, fam)
    reports = [best_schedule, _article_drop(config)]
    how = "evaluated"
    if article == "optimize":
        try:
            drop = _optimize_article(config, goal, method, max_evaluations, seed)
        except Interrupted as exc:
            exc.partial = _partial(fam, search, goal, config, method, settings, started)
            raise
        reports[1] = drop
        how = f"optimized by {method}"
    if quasi is not None:
        reports.append(quasi)
    try:
        evaluated = evaluate_schedules(reports, fam, config, goal, cases)
    except Interrupted as exc:
        # Ctrl-C during the report: the finished search is kept as a partial result.
        exc.partial = _partial(fam, search, goal, config, method, settings, started)
        raise
    best_report, article_report = evaluated[0], evaluated[1]
    return DesignResult(
        family=fam.name,
        method=method,
        schedule=best_schedule,
        parameters=fam.parameters(search.x),
        best=best_report,
        article=article_report,
        article_how=how if article == "optimize" else "the article's optimum drop, evaluated",
        quasi_static=evaluated[2] if quasi is not None else None,
        evaluations=search.evaluations,
        runs=goal.runs + len(reports) * (len(cases) + 1),
        termination=search.termination,
        wall_time_s=time.perf_counter() - started,
        history=goal.history(),
        config=nominal.replace(current=best_schedule),
        settings=settings,
    )


def _coil_tau(config: Config) -> float:
    return float(getattr(config.model.fluid, "coil_time_constant_s", 0.0))


def _article_drop(config: Config) -> CurrentSchedule:
    """The article's optimum drop, placed on this run-up as on the article's (t₀ = 10.2 s)."""
    t, dt = ARTICLE_OPTIMUM
    t0 = getattr(config.speed, "start_s", 10.2)
    return LinearCurrentRamp.drop(t - 10.2 + t0, dt)


def _optimize_article(
    config: Config, goal: DesignObjective, method: str, budget: int, seed: int
) -> CurrentSchedule:
    """The linear drop optimized with the same method, objective, cases and budget."""
    linear = make_family("linear", config.speed)
    assert isinstance(linear, LinearFamily)
    objective = DesignObjective(
        linear,
        config,
        objective=goal.objective,
        energy_weight=goal.energy_weight,
        cases=goal.cases,
    )
    found = minimize(
        method,
        objective,
        np.array(ARTICLE_START),
        linear.lower,
        linear.upper,
        names=linear.names,
        max_evaluations=budget,
        seed=seed,
    )
    return linear.schedule(found.x)


def _nominal(config: Config, family: Family) -> Config:
    """The configuration of the nominal case, starting where the design's runs start."""
    options = dataclasses.replace(config.options, start_time_s=family.start_time_s)
    return config.replace(options=options)


def evaluate_schedules(
    schedules: Sequence[CurrentSchedule],
    family: Family,
    config: Config,
    goal: DesignObjective,
    cases: Sequence[Case],
) -> list[ScheduleReport]:
    """Each schedule at the nominal case and every case of ``cases``, run to t_end, in one batch:
    the reports of ``design`` (R over the window and the whole run, energy, J)."""
    nominal = _nominal(config, family)
    nominal = nominal.replace(options=dataclasses.replace(nominal.options, record=False))
    configs: list[Config] = []
    for s in schedules:
        configs.append(nominal.replace(current=s))
        configs.extend(goal.configs(s))
    table = run_batch(configs, run_to_end=True)
    per = len(cases) + 1
    out = []
    for k, s in enumerate(schedules):
        rows = table.iloc[k * per : (k + 1) * per].reset_index(drop=True)
        out.append(_report(s, rows, cases, goal, configs[k * per : (k + 1) * per]))
    return out


def _report(
    schedule: CurrentSchedule,
    rows: pd.DataFrame,
    cases: Sequence[Case],
    goal: DesignObjective,
    configs: Sequence[Config],
) -> ScheduleReport:
    um_inf = math.inf

    def measures(r: pd.Series) -> dict[str, Any]:
        ok = int(r["status"]) == 0
        energy = float(r["coil_energy_a2s"]) if ok else math.nan
        window = float(r["R_um"]) if ok else um_inf
        run = float(r["R_run_um"]) if ok else um_inf
        peak = window if goal.objective == "window" else run
        j = peak + goal.energy_weight * energy if goal.energy_weight > 0 else peak
        return {
            "R_um": window,
            "R_run_um": run,
            "coil_energy_a2s": energy,
            "J_um": j if ok else um_inf,
            "status": str(r["status_name"]),
            "error": str(r["error"]),
        }

    first = measures(rows.iloc[0])
    table = pd.DataFrame(
        [{**c.to_dict(), **measures(rows.iloc[k + 1])} for k, c in enumerate(cases)]
    )
    return ScheduleReport(
        schedule=schedule,
        R_um=first["R_um"],
        R_run_um=first["R_run_um"],
        coil_energy_a2s=first["coil_energy_a2s"],
        worst_case_R_um=float(table["R_um"].max()),
        worst_case_R_run_um=float(table["R_run_um"].max()),
        value=float(table["J_um"].max()),
        cases=table,
    )


def evaluate_schedule(
    schedule: CurrentSchedule,
    *,
    objective: str = "window",
    energy_weight: float = 0.0,
    robust: Mapping[str, Sequence[float]] | None = None,
    coil_time_constant_s: float | None = None,
    config: Config | None = None,
    start_time_s: float | None = None,
) -> ScheduleReport:
    """One schedule on a design's footing (the same report as ``DesignResult.best``): R over
    the window and the run at the nominal case, the worst case over ``robust``, J."""
    config = Config.article() if config is None else _of_type("config", config, Config)
    config = coil_model(config, coil_time_constant_s)
    fam = make_family("linear", config.speed)
    if start_time_s is not None:
        fam = dataclasses.replace(fam, start_time_s=float(start_time_s))
    cases = robust_cases(robust, config)
    goal = DesignObjective(
        fam, config, objective=objective, energy_weight=energy_weight, cases=cases
    )
    return evaluate_schedules([schedule], fam, config, goal, cases)[0]


def _partial(
    fam: Family,
    search: SearchResult,
    goal: DesignObjective,
    config: Config,
    method: str,
    settings: dict[str, Any],
    started: float,
) -> DesignResult | None:
    """The interrupted search as a result: the best candidate so far with what the history
    knows of it (no new runs: Ctrl-C means stop)."""
    row = goal.best()
    if row is None:
        return None
    x = np.array([row[n] for n in fam.names])
    schedule = fam.schedule(x)
    cases = goal.cases
    labels = [c.label() for c in cases]
    table = pd.DataFrame(
        [
            {
                **c.to_dict(),
                "R_um": row[f"R_um[{lab}]"],
                "R_run_um": row[f"R_run_um[{lab}]"],
                "coil_energy_a2s": row[f"coil_energy_a2s[{lab}]"],
                "J_um": row[f"J_um[{lab}]"],
                "status": "ok",
                "error": "",
            }
            for c, lab in zip(cases, labels, strict=True)
        ]
    )
    report = ScheduleReport(
        schedule=schedule,
        R_um=math.nan,  # the nominal case is run only for the report
        R_run_um=math.nan,
        coil_energy_a2s=math.nan,
        worst_case_R_um=row["worst_case_R_um"],
        worst_case_R_run_um=row["worst_case_R_run_um"],
        value=row["value"],
        cases=table,
    )
    empty = ScheduleReport(
        schedule=_article_drop(config),
        R_um=math.nan,
        R_run_um=math.nan,
        coil_energy_a2s=math.nan,
        worst_case_R_um=math.nan,
        worst_case_R_run_um=math.nan,
        value=math.nan,
        cases=pd.DataFrame(),
    )
    return DesignResult(
        family=fam.name,
        method=method,
        schedule=schedule,
        parameters=fam.parameters(x),
        best=report,
        article=empty,
        article_how="not evaluated (interrupted)",
        quasi_static=None,
        evaluations=goal.evaluations,
        runs=goal.runs,
        termination="cancelled",
        wall_time_s=time.perf_counter() - started,
        history=goal.history(),
        config=_nominal(config, fam).replace(current=schedule),
        settings=settings,
    )
