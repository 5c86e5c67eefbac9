"""One entry point to the optimal ascent of a scenario, by the direct or the indirect method.

* orbital targets: ``direct`` is Hermite-Simpson collocation (CasADi + IPOPT, the
  ``[optimal]`` extra); ``indirect`` is the Euler-Lagrange multiple shooting of
  :mod:`.indirect_ascent`, which bootstraps itself (vacuum linear tangent, then
  continuation in density) and needs no CasADi, except from a start in orbit, where it
  starts from the direct optimum (:func:`~.indirect_ascent.solve_from_direct`);
* flat-body horizontal targets (the lunar-ascent benchmark, the flat-Earth SSTO): both.

A solver that does not converge gives ``converged = False`` with its message, residuals
and how far it got, never a silently wrong answer nor a traceback.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from ascentgym.baselines.optimal.errors import SOLVE_FAILURES
from ascentgym.baselines.optimal.indirect import solve_horizontal_minimum_time
from ascentgym.baselines.optimal.phases import starts_in_orbit
from ascentgym.envs.physics.scenario import HorizontalTarget, Scenario

Method = Literal["indirect", "direct"]


@dataclass(frozen=True)
class Optimum:
    """An optimal trajectory (SI units): samples in time order, a repeated time between
    phases. ``costates`` only for the indirect method. ``solve_time_s`` is the whole
    solve's wall time (guesses and every attempt included); the direct method splits it
    into building the NLP (``build_time_s``) and IPOPT (``nlp_time_s``). A failed solve
    has ``converged = False``, its scaled ``residuals`` and its ``progress`` (how far the
    continuation got, or which stage failed). ``coasts_s`` are the coast durations
    (optimised with ``optimize_coasts``), ``coast_sensitivities_kg_s`` the switching
    function ``dm_f/dc`` of each (zero at an optimised coast)."""

    method: Method
    converged: bool
    message: str
    residual: float
    final_time_s: float
    solve_time_s: float
    times_s: np.ndarray
    states: np.ndarray
    directions: np.ndarray
    costates: np.ndarray | None = None
    residuals: np.ndarray = field(default_factory=lambda: np.zeros(0))
    progress: str = ""
    build_time_s: float = math.nan
    nlp_time_s: float = math.nan
    coasts_s: tuple[float, ...] = ()
    coast_sensitivities_kg_s: tuple[float, ...] = ()

    @property
    def final_mass_kg(self) -> float:
        return float(self.states[-1, 6])


def solve_optimum(
    scenario: Scenario,
    method: Method = "indirect",
    intervals: int = 20,
    optimize_coasts: bool = False,
) -> Optimum:
    """The optimum of ``scenario`` on its vehicle's timeline; ``intervals`` per phase for
    the direct method; ``optimize_coasts`` frees the coast durations (the timeline then
    moves with them: see :func:`~.indirect_ascent.solve_indirect`). Never raises for a
    problem it cannot solve: the :class:`Optimum` says ``converged = False`` and why."""
    started = time.perf_counter()
    try:
        return _solved(scenario, method, intervals, optimize_coasts)
    except SOLVE_FAILURES as error:
        return _failed(method, error, time.perf_counter() - started)


def _solved(scenario: Scenario, method: Method, intervals: int, optimize_coasts: bool) -> Optimum:
    if isinstance(scenario.target, HorizontalTarget) and method == "indirect":
        if optimize_coasts:
            raise ValueError("the flat-body horizontal target is one burn: it has no coast")
        return _from_indirect(solve_horizontal_minimum_time(scenario))
    if method == "indirect":
        from ascentgym.baselines.optimal.indirect_ascent import solve_from_direct, solve_indirect

        if starts_in_orbit(scenario):  # the bootstrap's tangent law cannot follow the orbit
            return _from_indirect(solve_from_direct(scenario, optimize_coasts, intervals))
        return _from_indirect(solve_indirect(scenario, free_coasts=optimize_coasts))
    from ascentgym.baselines.optimal.direct import solve_direct  # CasADi: the optional extra

    direct = solve_direct(scenario, intervals_per_phase=intervals, free_coasts=optimize_coasts)
    return Optimum(
        "direct",
        True,
        "IPOPT converged",
        direct.constraint_violation,
        direct.final_time_s,
        direct.solve_time_s,
        direct.times_s,
        direct.states,
        direct.directions,
        build_time_s=direct.build_time_s,
        nlp_time_s=direct.nlp_time_s,
        coasts_s=direct.coasts_s,
        coast_sensitivities_kg_s=direct.coast_sensitivities_kg_s,
    )


def _from_indirect(solution) -> Optimum:
    coasts: tuple[float, ...] = ()
    sensitivities: tuple[float, ...] = ()
    problem = getattr(solution, "problem", None)  # the multi-phase shooting's
    if problem is not None and problem.coasts:
        durations = problem.arc_durations(problem.unpack(solution.x)[2])[problem.coasts]
        coasts = tuple(float(c) for c in durations)
        sensitivities = tuple(float(v) for v in solution.coast_mass_sensitivities_kg_s)
    return Optimum(
        "indirect",
        True,
        "shooting converged",
        float(np.abs(solution.residuals).max()),
        solution.final_time_s,
        solution.solve_time_s,
        solution.times_s,
        solution.states,
        solution.directions,
        solution.costates,
        residuals=np.asarray(solution.residuals),
        coasts_s=tuple(coasts),
        coast_sensitivities_kg_s=sensitivities,
    )


def _failed(method: Method, error: Exception, elapsed_s: float) -> Optimum:
    residuals = np.asarray(getattr(error, "residuals", np.array([math.inf])), dtype=float)
    progress = getattr(error, "progress", "") or f"stopped by {type(error).__name__}"
    return Optimum(
        method,
        False,
        str(error),
        float(np.abs(residuals).max()) if residuals.size else math.inf,
        math.nan,
        elapsed_s,
        np.zeros(0),
        np.zeros((0, 7)),
        np.zeros((0, 3)),
        residuals=residuals,
        progress=progress,
    )
