"""The evaluation harness: every guidance law flown the same way, judged against the optimum.

Each law is a :class:`~ascentgym.baselines.guidance.policy.GuidancePolicy` flown by
:func:`~ascentgym.baselines.guidance.policy.fly` in ``Ascent-v0``. Its figures:

* ``final_mass_kg``, ``perigee_altitude_km``, ``apogee_altitude_km``, ``inclination_deg``,
  ``success`` (inside the mission file's tolerances, no crash, no envelope violation);
* ``dv_gap_mps = g0 Isp_last ln(m_optimal / m_final)``: the delta-v the law wastes
  against the Euler-Lagrange optimum of the nominal mission (the indirect method's
  multiple shooting), in the last stage's currency.

The nominal flight is seed 0 without dispersions. With ``episodes`` > 1 the law flies
episodes ``seed + k`` (default ``seed = EVAL_SEED``, seeds that training never starts
from; dispersed, if asked), and the figures gain ``success_rate`` (with
``success_rate_wilson95``, its 95 % interval), ``episodes`` and mean / standard deviation
entries. Under dispersions each episode is also judged against its own
optimum (:mod:`.own_optimum`: the optimum of that draw, solved as if it were known):
``own_optimum_dv_gap_mps_mean`` / ``_p95`` / ``_max`` over the episodes inside the
tolerances. ``decision_time_us_median`` (``_mean``, ``_max``) is the median (mean,
largest) wall time of one guidance decision (one ``action`` call for one flight), in
microseconds: for a re-planning law the median is a step between re-plans, the mean and
the largest include them. Laws that take a batch
(:data:`BATCHED_LAWS`) fly their episodes in one
:class:`~ascentgym.envs.vector_env.AscentVectorEnv`, whose copy seeded ``s`` flies as a
single env seeded ``s``; their decision time is that of the nominal flight's one-flight
decisions.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from ascentgym.agents.own_optimum import FlightOptimum, OwnOptimumCache
from ascentgym.agents.success_interval import wilson_interval
from ascentgym.baselines.guidance.policy import FlightRecord, GuidancePolicy, fly
from ascentgym.envs.config import ExperimentSpec
from ascentgym.envs.physics.constants import G0
from ascentgym.envs.physics.scenario import Scenario
from ascentgym.envs.physics.schema import to_dict
from tqdm import tqdm

#: First seed of the evaluation episodes (training copies start from the run's seed + i).
EVAL_SEED = 1_000_000
#: Laws whose ``action`` takes a batch of observations (one row per flight).
BATCHED_LAWS = frozenset({"ppo"})


@dataclass(frozen=True)
class Reference:
    """The optimum a law is judged against: final mass (kg), the last stage's vacuum Isp
    (s), the optimum's record for the plots and its open-loop replay policy; the nominal
    scenario it solves."""

    scenario: Scenario
    final_mass_kg: float
    last_isp_s: float
    record: FlightRecord | None
    open_loop: GuidancePolicy | None = None
    optimum: Any = None  #: the solver's result (baselines.optimum.Optimum)
    #: The indirect method's ShootingSolution, which warm re-solves start from.
    shooting: Any = None


def make_env(spec: ExperimentSpec, dispersions: bool = False) -> gym.Env:
    import ascentgym.envs.registration  # noqa: F401  (registers the envs)

    if dispersions:
        spec = spec.drawing(dispersions=True)
    return gym.make("ascentgym/Ascent-v0", experiment=spec)


def dv_gap_mps(reference: Reference, final_mass_kg: float) -> float:
    """g0 Isp_last ln(m_optimal / m_final), m/s (negative: more mass than the optimum)."""
    return G0 * reference.last_isp_s * math.log(reference.final_mass_kg / final_mass_kg)


def flight_figures(info: dict[str, Any], reference: Reference) -> dict[str, Any]:
    """One episode's figures at the report's units (km, deg, kg, m/s)."""
    return {
        "final_mass_kg": info["final_mass_kg"],
        "dv_gap_mps": dv_gap_mps(reference, info["final_mass_kg"]),
        "perigee_altitude_km": info["perigee_altitude_m"] / 1e3,
        "apogee_altitude_km": info["apogee_altitude_m"] / 1e3,
        "inclination_deg": math.degrees(info["inclination_rad"]),
        "perigee_error_km": info["perigee_error_m"] / 1e3,
        "apogee_error_km": info["apogee_error_m"] / 1e3,
        "inclination_error_deg": math.degrees(info["inclination_error_rad"]),
        "success": bool(info["is_success"]),
    }


def with_own_optimum(figures: dict[str, Any], own: FlightOptimum) -> dict[str, Any]:
    """An episode's figures with its own optimum's mass, method and the gap to it (m/s)."""
    return {
        **figures,
        "seed": own.seed,
        "own_optimum_final_mass_kg": own.final_mass_kg,
        "own_optimum_method": own.method,
        "own_optimum_dv_gap_mps": own.dv_gap_mps(figures["final_mass_kg"]),
    }


def spread(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Success rate and its 95 % interval (:mod:`.success_interval`), and mean / standard
    deviation / worst of the episode figures; with own optima, the gap to them over the
    episodes inside the tolerances (NaN when none is) and how many optima each method
    solved."""
    successes = sum(bool(e["success"]) for e in episodes)
    out: dict[str, Any] = {
        "episodes": len(episodes),
        "success_rate": float(np.mean([e["success"] for e in episodes])),
        "success_rate_wilson95": list(wilson_interval(successes, len(episodes))),
    }
    if episodes and "own_optimum_dv_gap_mps" in episodes[0]:
        gaps = np.array([e["own_optimum_dv_gap_mps"] for e in episodes if e["success"]])
        gaps = gaps[np.isfinite(gaps)]
        for name, value in (("mean", np.mean), ("p95", lambda g: np.percentile(g, 95)),
                            ("max", np.max)):
            out[f"own_optimum_dv_gap_mps_{name}"] = float(value(gaps)) if gaps.size else math.nan
        methods = [e["own_optimum_method"] for e in episodes]
        out["own_optimum_methods"] = {m: methods.count(m) for m in sorted(set(methods))}
    for key in ("final_mass_kg", "dv_gap_mps", "perigee_altitude_km", "apogee_altitude_km"):
        values = np.array([e[key] for e in episodes])
        out[f"{key}_mean"] = float(values.mean())
        out[f"{key}_std"] = float(values.std())
    for key in ("perigee_error_km", "apogee_error_km", "inclination_error_deg"):
        values = np.abs([e[key] for e in episodes])
        out[f"abs_{key}_mean"] = float(values.mean())
        out[f"abs_{key}_max"] = float(values.max())
    perigees = np.array([e["perigee_altitude_km"] for e in episodes])
    out["perigee_above_450km_rate"] = float(np.mean(perigees > 450.0))
    return out


@dataclass
class LawResult:
    """A law's figures, its nominal flight and its repeated episodes' figures."""

    figures: dict[str, Any]
    record: FlightRecord
    episodes: list[dict[str, Any]]


@dataclass
class TimedLaw:
    """``law`` with the wall time (s) of each of its ``action`` calls kept in ``times_s``."""

    law: GuidancePolicy
    times_s: list[float]

    @property
    def name(self) -> str:
        return self.law.name

    def reset(self, task: Any) -> None:
        self.law.reset(task)

    def action(self, observation: np.ndarray, task: Any) -> np.ndarray:
        started = time.perf_counter()
        action = self.law.action(observation, task)
        self.times_s.append(time.perf_counter() - started)
        return action


def fly_batched(
    spec: ExperimentSpec, law: GuidancePolicy, seeds: list[int], dispersions: bool
) -> list[dict[str, Any]]:
    """The final ``info`` of the first episode of each seed, all flown together in one
    :class:`~ascentgym.envs.vector_env.AscentVectorEnv` (copy ``k`` seeded ``seeds[k]``)
    by a law whose ``action`` takes the batch of observations."""
    from ascentgym.envs.vector_env import AscentVectorEnv

    if dispersions:
        spec = spec.drawing(dispersions=True)
    venv = AscentVectorEnv(len(seeds), experiment=spec, autoreset_mode="SameStep")
    observation, _ = venv.reset(seed=list(seeds))
    law.reset(venv.task)
    infos: list[dict[str, Any] | None] = [None] * len(seeds)
    while any(info is None for info in infos):
        observation, _, terminated, truncated, step_info = venv.step(
            law.action(observation, venv.task)
        )
        final = step_info.get("final_info", {})
        for k in np.flatnonzero(terminated | truncated):
            if infos[k] is None:
                infos[k] = {
                    key: value[k].item()
                    for key, value in final.items()
                    if not key.startswith("_") and not isinstance(value, dict)
                }
    return infos


def fly_nominal(law: GuidancePolicy, spec: ExperimentSpec, reference: Reference) -> tuple[
    TimedLaw, FlightRecord, dict[str, Any]
]:
    """``law`` timed, its nominal flight (seed 0, no dispersions) and that flight's figures."""
    timed = TimedLaw(law, [])
    record = fly(make_env(spec), timed, seed=0)
    return timed, record, flight_figures(record.info, reference)


def fly_episodes(
    timed: TimedLaw,
    spec: ExperimentSpec,
    seeds: list[int],
    dispersions: bool,
    batched: bool | None = None,
) -> list[dict[str, Any]]:
    """The final ``info`` of the episode of each seed: together in one batch
    (:func:`fly_batched`, untimed) when ``batched`` (default: the law is in
    :data:`BATCHED_LAWS`), else one after another in one env, each decision timed."""
    if timed.name in BATCHED_LAWS if batched is None else batched:
        return fly_batched(spec, timed.law, seeds, dispersions)
    env = make_env(spec, dispersions)
    return [
        fly(env, timed, seed=s).info
        for s in tqdm(seeds, desc=f"{timed.name} episodes", unit="ep", leave=False)
    ]


def judge_episodes(
    infos: list[dict[str, Any]],
    reference: Reference,
    dispersions: bool,
    own_optima: list[FlightOptimum] | None,
    faults: bool = False,
) -> list[dict[str, Any]]:
    """The episodes' figures; under dispersions against their own optima too, when given;
    with ``faults`` judged as faulted flights (:func:`.faulted.faulted_figures`, against
    their faulted flights' optima when given)."""
    flown = [flight_figures(info, reference) for info in infos]
    if faults:
        from ascentgym.agents.faulted import faulted_figures

        owns = own_optima or [None] * len(flown)
        flown = [faulted_figures(f, i, o) for f, i, o in zip(flown, infos, owns, strict=True)]
    elif dispersions and own_optima is not None:
        flown = [with_own_optimum(f, own) for f, own in zip(flown, own_optima, strict=True)]
    return flown


def add_spread(
    figures: dict[str, Any],
    flown: list[dict[str, Any]],
    dispersions: bool,
    seed: int,
    wall_s: float,
    faults: bool = False,
) -> dict[str, Any]:
    """``figures["dispersed"]`` (or ``["episodes"]``; with ``faults`` ``["faulted"]``, with
    the :func:`.faulted.faulted_spread` too): the :func:`spread` of ``flown``, their first
    seed and the wall time (s) they took; returns that entry."""
    judged: dict[str, Any] = {}
    if faults:
        from ascentgym.agents.faulted import faulted_spread

        judged = faulted_spread(flown)
    key = "faulted" if faults else "dispersed" if dispersions else "episodes"
    figures[key] = {**spread(flown), **judged, "seed": seed, "episodes_wall_s": wall_s}
    return figures[key]


def add_timing(figures: dict[str, Any], times_s: list[float]) -> None:
    """The decision-time figures (µs) of ``times_s`` (one guidance decision each), in
    ``figures`` and in its dispersed and faulted entries."""
    decisions = np.array(times_s) * 1e6
    timing = {
        "decision_time_us_median": float(np.median(decisions)),
        "decision_time_us_mean": float(decisions.mean()),
        "decision_time_us_max": float(decisions.max()),
    }
    figures.update(timing)
    for key in ("dispersed", "faulted"):
        if key in figures:
            figures[key].update(timing)


def evaluate_law(
    law: GuidancePolicy,
    spec: ExperimentSpec,
    reference: Reference,
    episodes: int = 1,
    dispersions: bool = False,
    seed: int = EVAL_SEED,
    own_optima: list[FlightOptimum] | None = None,
    batched: bool | None = None,
    faults: bool = False,
) -> LawResult:
    """Figures of ``law``: the nominal flight, plus the spread over ``episodes`` seeded
    ``seed + k`` (under dispersions judged against ``own_optima[k]`` too, when given);
    ``batched`` (default: the law is in :data:`BATCHED_LAWS`) flies them together. With
    ``faults`` the episodes draw the experiment's ``[faults]`` (and, with ``dispersions``,
    the dispersions), under ``faulted`` (:mod:`.faulted`; ``own_optima`` their faulted
    flights' optima)."""
    timed, record, figures = fly_nominal(law, spec, reference)
    flown: list[dict[str, Any]] = []
    if episodes > 1 or dispersions or faults:
        seeds = [seed + k for k in range(episodes)]
        started = time.perf_counter()
        flown_spec = spec.drawing(faults=faults or None)
        infos = fly_episodes(timed, flown_spec, seeds, dispersions, batched)
        wall = time.perf_counter() - started
        flown = judge_episodes(infos, reference, dispersions, own_optima, faults)
        add_spread(figures, flown, dispersions, seed, wall, faults)
    add_timing(figures, timed.times_s)
    return LawResult(figures, record, flown)


def reference_optimum(spec: ExperimentSpec) -> Reference:
    """The Euler-Lagrange (indirect) optimum of the nominal mission, with its open-loop
    replay (solved once per vehicle and mission in a process)."""
    from ascentgym.baselines.guidance.open_loop import solve_open_loop

    key = json.dumps(to_dict((spec.vehicle, spec.mission)), sort_keys=True)
    if key not in _REFERENCES:
        scenario = make_env(spec).unwrapped.task.scenario
        from ascentgym.baselines.optimal.indirect_ascent import solve_indirect

        solved = solve_open_loop(scenario)
        isp = scenario.vehicle.last_stage.isp_vac_s
        _REFERENCES[key] = Reference(
            scenario,
            solved.optimum.final_mass_kg,
            isp,
            solved.record,
            solved.policy,
            solved.optimum,
            solve_indirect(scenario),
        )
    return _REFERENCES[key]


_REFERENCES: dict[str, Reference] = {}


def evaluate_laws(
    laws: dict[str, Callable[[], GuidancePolicy]],
    spec: ExperimentSpec,
    reference: Reference,
    episodes: int = 1,
    dispersions: bool = False,
    seed: int = EVAL_SEED,
    cache: OwnOptimumCache | None = None,
    faults: bool = False,
) -> dict[str, LawResult]:
    """Every law of ``laws`` (name -> factory) through :func:`evaluate_law`; under
    dispersions (or ``faults``) the episodes' own optima come from ``cache`` (default: the
    user's cache folder), solved once for all laws."""
    own = None
    if dispersions or faults:
        cache = cache or OwnOptimumCache(spec, faulted=faults)
        seeds = [seed + k for k in range(episodes)]
        own = cache.optima(reference.shooting, reference.scenario, seeds)
    return {
        name: evaluate_law(
            factory(), spec, reference, episodes, dispersions, seed, own, faults=faults
        )
        for name, factory in tqdm(laws.items(), desc="guidance laws", unit="law")
    }


def mass_to_go_figures(
    reference: Reference, record: FlightRecord, every_s: float
) -> list[dict[str, Any]]:
    """m*(t), the optimal final mass from the nominal flight's state every ``every_s``
    seconds (:mod:`ascentgym.baselines.optimal.mass_to_go`; needs CasADi)."""
    from ascentgym.baselines.optimal.mass_to_go import optimal_mass_to_go

    times = np.arange(0.0, float(record.times[-1]), every_s).tolist()
    with tqdm(desc=f"m*(t) of {record.policy}", unit="solve", leave=False) as bar:

        def step(note: str) -> None:
            bar.set_postfix_str(note, refresh=False)
            bar.update(1)

        solved = optimal_mass_to_go(reference.scenario, record, times, progress=step)
    return [
        {
            "time_s": m.time_s,
            "optimal_final_mass_kg": m.final_mass_kg,
            "converged": m.converged,
            "message": m.message,
        }
        for m in solved
    ]


def evaluate_policy_nominal(run_dir: Path, spec: ExperimentSpec) -> dict[str, Any]:
    """The run's PPO policy on the nominal mission (for ``metrics.json``)."""
    from ascentgym.agents.ppo_policy import PPOGuidance

    record = fly(make_env(spec), PPOGuidance.load(run_dir), seed=0)
    return flight_figures(record.info, reference_optimum(spec))
