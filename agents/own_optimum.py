"""Each dispersed flight's own optimum: the best any guidance could do on that exact draw.

A dispersed episode seeded ``s`` flies the vehicle and air that
:func:`~ascentgym.envs.dispersions.draw_dispersion` draws from the env's generator seeded
``s`` (the env draws nothing else before it). :func:`flight_scenario` is that flight as a
:class:`~ascentgym.envs.physics.scenario.Scenario`: the vehicle from
``Scenario.vehicle_with`` (thrust, Isp, dry mass, drag and density scales) and the drawn
peak wind as a tabulated :class:`~ascentgym.envs.physics.atmosphere.WindProfile` over the
env's own shape :data:`~ascentgym.envs.physics.dynamics.WIND_SHAPE`. Both are piecewise
linear in altitude, so the profile on the union of their levels is the env's air velocity
exactly.

:func:`solve_flight_optimum` solves it as if the draw were known before launch, and
records the method:

* ``indirect``: a calm draw, by the Euler-Lagrange multiple shooting re-solved warm from
  the nominal optimum (:func:`~ascentgym.baselines.optimal.indirect_ascent.resolve`), cold
  (:func:`~ascentgym.baselines.optimal.indirect_ascent.solve_indirect`) if that fails;
* ``indirect+wind_adjoint`` (default for a windy draw; the costates refuse wind): the
  indirect optimum of the same draw in calm air plus the first-order effect of the wind
  from its costates (:func:`wind_sensitivity_kg`, a quadrature along the solution);
* ``direct`` (``wind_method="direct"``, or when the indirect method fails):
  Hermite-Simpson collocation (:func:`~ascentgym.baselines.optimal.direct.solve_direct`,
  20 intervals per phase) started from the nominal optimum's pitch.

Why the adjoint by default: on the 2-core machine the direct method takes 3-8 s of CPU
per draw even started from the calm draw's optimum (48-132 IPOPT iterations), too slow
for 500 episodes, while the wind changes the optimum by only 1-40 g; on the draws checked
the adjoint term matches the direct method's windy-minus-calm difference to 2e-4 kg.

A faulted episode (``[faults]`` on) is judged against the optimum of its faulted flight
(:func:`solve_faulted_flight_optimum`): the draw's own optimum (above, in calm air) flown
to the fault, then :func:`~ascentgym.baselines.optimal.faulted.faulted_optimum` from the
state there, to the target or else the mission's ``[rescue]`` orbit. A dispersed wind is
left out of it (its effect, 1-40 g, is far below a fault's); the ``orbit`` it reaches is
kept beside the mass.

:class:`OwnOptimumCache` keeps the solved figures in a JSON file per experiment (the
resolved vehicle, mission and dispersion spec, and the fault spec for faulted episodes)
under ``~/.cache/ascentgym/own_optima`` (``$XDG_CACHE_HOME`` honoured), keyed by the
episode's seed.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from ascentgym.baselines.optimal.costate_flow import take_rows
from ascentgym.baselines.optimal.errors import NotConvergedError
from ascentgym.envs.config import ExperimentSpec
from ascentgym.envs.dispersions import draw_dispersion
from ascentgym.envs.faults import draw_fault
from ascentgym.envs.physics.atmosphere import WindProfile
from ascentgym.envs.physics.backend import ARRAY
from ascentgym.envs.physics.constants import G0
from ascentgym.envs.physics.dynamics import WIND_SHAPE, AscentDynamics
from ascentgym.envs.physics.scenario import Scenario
from ascentgym.envs.physics.schema import to_dict
from ascentgym.envs.physics.vehicle import Dispersion
from gymnasium.utils import seeding

#: Collocation intervals per phase of the direct method's per-flight optimum (its default;
#: 478.947 kg on the default mission against 478.971 kg by the indirect method).
DIRECT_INTERVALS = 20
#: How a windy draw is solved (see :func:`flight_solution`).
WIND_METHODS = ("adjoint", "direct")
#: The cache file is written after every this many new optima.
SAVE_EVERY = 25
#: Part of the cache key: raised whenever this module's optima change for the same spec.
CACHE_VERSION = 2


@dataclass(frozen=True)
class FlightOptimum:
    """The optimum of one flight: final mass (kg), the last stage's vacuum Isp on that
    draw (s), the method that solved it, its solve time (s) and, when no method
    converged, ``converged = False`` with the solvers' messages."""

    seed: int
    final_mass_kg: float
    last_isp_s: float
    method: str  #: "indirect", "direct" or "none"
    solve_time_s: float
    converged: bool
    message: str = ""
    #: A faulted flight's: the orbit its optimum reaches ("target", "rescue" or "lost").
    orbit: str = "target"

    def dv_gap_mps(self, final_mass_kg: float) -> float:
        """g0 Isp_last ln(m_own / m_final), m/s (NaN when the optimum did not converge)."""
        if not self.converged:
            return math.nan
        return G0 * self.last_isp_s * math.log(self.final_mass_kg / final_mass_kg)


def drawn_wind_profile(scenario: Scenario, wind_east_north_mps: tuple[float, float]) -> Any:
    """The air's wind profile of a flight: the mission's table (if any) plus the drawn peak
    wind (east, north, m/s) times :data:`WIND_SHAPE`, on the union of their levels; the
    mission's own profile (or ``None``) when the draw is calm."""
    east_peak, north_peak = wind_east_north_mps
    if east_peak == 0.0 and north_peak == 0.0:
        return scenario.wind
    levels = np.asarray(WIND_SHAPE[0], dtype=float)
    if scenario.wind is not None:
        levels = np.union1d(levels, scenario.wind.altitudes_m)
    shape = np.interp(levels, WIND_SHAPE[0], WIND_SHAPE[1])
    east, north = shape * east_peak, shape * north_peak
    if scenario.wind is not None:
        table_east, table_north = scenario.wind.east_north(levels, ARRAY)
        east, north = east + table_east, north + table_north
    # The air moves toward direction + pi: east = -s sin(dir), north = -s cos(dir).
    return WindProfile(levels, np.hypot(east, north), np.arctan2(-east, -north))


def flight_draw(spec: ExperimentSpec, scenario: Scenario, seed: int):
    """The dispersion and peak wind (east, north, m/s) of the dispersed episode seeded
    ``seed``: the env's own draw from its generator (``gymnasium.utils.seeding.np_random``),
    with ``spec``'s dispersions enabled."""
    rng, _ = seeding.np_random(seed)
    dispersions = replace(spec.dispersions, enabled=True)
    return draw_dispersion(dispersions, len(scenario.vehicle.groups), rng)


def flight_scenario(spec: ExperimentSpec, scenario: Scenario, seed: int) -> Scenario:
    """The nominal ``scenario`` with the vehicle and air of the episode seeded ``seed``."""
    dispersion, wind = flight_draw(spec, scenario, seed)
    vehicle = scenario.vehicle_with(dispersion)
    initial_state = scenario.initial_state.copy()
    initial_state[6] = vehicle.liftoff_mass_kg  # the dry masses are drawn too
    return replace(
        scenario,
        vehicle=vehicle,
        wind=drawn_wind_profile(scenario, wind),
        initial_state=initial_state,
    )


def flight_solution(
    nominal: Any, scenario: Scenario, wind_method: str = "adjoint"
) -> tuple[str, Any, float, list[str]]:
    """``(method, solution, final_mass_kg, messages)``: the optimum of the flight
    ``scenario`` (from :func:`flight_scenario`), warm from ``nominal`` (the nominal
    mission's :class:`~ascentgym.baselines.optimal.indirect_ascent.ShootingSolution`).

    A windy draw is solved by ``wind_method``: "adjoint", the indirect optimum of the calm
    draw plus :func:`wind_sensitivity_kg` (its solution is the calm one), or "direct".
    ``method`` is "none", ``solution`` None and the mass NaN when nothing converged, the
    messages saying why."""
    if wind_method not in WIND_METHODS:
        raise ValueError(f"wind_method must be one of {WIND_METHODS}, got {wind_method!r}")
    messages: list[str] = []
    calm_draw = scenario.wind is nominal.scenario.wind
    if calm_draw or wind_method == "adjoint":
        calm = scenario if calm_draw else replace(scenario, wind=nominal.scenario.wind)
        solution = _indirect(nominal, calm, messages)
        if solution is not None:
            if calm_draw:
                return "indirect", solution, solution.final_mass_kg, messages
            mass = solution.final_mass_kg + wind_sensitivity_kg(solution, scenario)
            return "indirect+wind_adjoint", solution, mass, messages
    from ascentgym.baselines.optimal.direct import solve_direct  # CasADi: the optional extra
    from ascentgym.baselines.optimal.plan import make_plan

    plan = make_plan(nominal.scenario, nominal)
    try:
        solution = solve_direct(
            scenario,
            DIRECT_INTERVALS,
            guess_pitch=lambda t: float(np.interp(t, plan.times_s, plan.pitch_rad)),
        )
    except NotConvergedError as error:
        messages.append(f"direct: {error}")
        return "none", None, math.nan, messages
    return "direct", solution, solution.final_mass_kg, messages


def _indirect(nominal: Any, scenario: Scenario, messages: list[str]) -> Any:
    """The indirect optimum of ``scenario``: warm from ``nominal``, else cold; None (and
    the reasons in ``messages``) when neither converges."""
    from ascentgym.baselines.optimal.indirect_ascent import resolve, solve_indirect
    from ascentgym.baselines.optimal.phases import optimisation_start

    start_s, y0 = optimisation_start(scenario)
    try:
        return resolve(replace(nominal, scenario=scenario), start_s, y0)
    except NotConvergedError as error:
        messages.append(f"indirect warm: {error}")
    try:
        return solve_indirect(scenario)
    except NotConvergedError as error:
        messages.append(f"indirect cold: {error}")
    return None


def wind_sensitivity_kg(solution: Any, windy: Scenario) -> float:
    """First-order change (kg) of the optimal final mass of ``solution`` (an indirect
    optimum in calm air) when its air gains ``windy.wind``: by the envelope theorem the
    optimal cost -m_f changes by the integral of lambda . (f_windy - f_calm) along the
    optimal flight (costates with lambda_m(t_f) = -1; Bryson & Ho, *Applied Optimal
    Control*, 1975, sec. 3.4 on the sensitivity of the optimal return), so
    dm_f = -int lambda . df dt, by the trapezoid rule over the solve's own RK4 samples.
    On two default-mission draws it agrees with the direct method's windy-minus-calm
    difference to 2e-4 kg (``tests/test_own_optimum.py``)."""
    problem = solution.problem
    flight_times, times, samples, segments = problem.dense(solution.x)
    params = take_rows(problem.params, segments)
    u = solution.directions
    direction = (u[:, 0], u[:, 1], u[:, 2])
    states = samples[:, :7]
    windy_rates = AscentDynamics.for_scenario(windy).derivatives(
        times, states, direction, params, ARRAY
    )
    calm_rates = problem.dynamics.derivatives(times, states, direction, params, ARRAY)
    power = np.sum(samples[:, 7:] * (windy_rates - calm_rates), axis=1)
    return float(-np.trapezoid(power, flight_times))


def solve_flight_optimum(
    nominal: Any, scenario: Scenario, seed: int, wind_method: str = "adjoint"
) -> FlightOptimum:
    """The figures of :func:`flight_solution` for the episode ``seed``."""
    started = time.perf_counter()
    method, _, mass, messages = flight_solution(nominal, scenario, wind_method)
    return FlightOptimum(
        seed,
        mass,
        scenario.vehicle.last_stage.isp_vac_s,
        method,
        time.perf_counter() - started,
        method != "none",
        "; ".join(messages),
    )


def faulted_flight(spec: ExperimentSpec, scenario: Scenario, seed: int):
    """The dispersion, peak wind and fault of the faulted episode seeded ``seed``: the
    env's own draws (the dispersions as ``spec`` has them, then the fault)."""
    rng, _ = seeding.np_random(seed)
    dispersion, wind = draw_dispersion(spec.dispersions, len(scenario.vehicle.groups), rng)
    fault = draw_fault(spec.faults, scenario.vehicle_with(dispersion), rng)
    return dispersion, wind, fault


def faulted_flight_solution(
    nominal: Any, spec: ExperimentSpec, scenario: Scenario, seed: int
) -> tuple[Any, Any, Any, list[str]]:
    """``(fault, faulted, unfaulted, messages)`` of the faulted episode ``seed``: its fault
    (``None``: none drawn), the faulted flight's
    :class:`~ascentgym.baselines.optimal.faulted.FaultedOptimum` (``None`` without a fault
    or an unfaulted optimum), the draw's own optimum in calm air (``nominal`` for a
    nominal draw; ``None`` when it does not converge) and the solvers' messages."""
    from ascentgym.baselines.optimal.faulted import faulted_optimum

    dispersion, _, fault = faulted_flight(spec, scenario, seed)
    messages: list[str] = []
    unfaulted = nominal
    if dispersion != Dispersion():
        vehicle = scenario.vehicle_with(dispersion)
        initial_state = scenario.initial_state.copy()
        initial_state[6] = vehicle.liftoff_mass_kg
        calm = replace(scenario, vehicle=vehicle, initial_state=initial_state)
        unfaulted = _indirect(nominal, calm, messages)
    if unfaulted is None or fault is None:
        return fault, None, unfaulted, messages
    solved = faulted_optimum(unfaulted, scenario.vehicle_with(dispersion, fault), fault)
    return fault, solved, unfaulted, messages + list(solved.messages)


def solve_faulted_flight_optimum(
    nominal: Any, spec: ExperimentSpec, scenario: Scenario, seed: int
) -> FlightOptimum:
    """The optimum of the faulted episode ``seed`` (module docstring), from ``nominal``
    (the nominal scenario's indirect optimum)."""
    from ascentgym.baselines.optimal.faulted import LOST

    started = time.perf_counter()
    _, solved, unfaulted, messages = faulted_flight_solution(nominal, spec, scenario, seed)
    if solved is not None:
        mass, orbit = solved.final_mass_kg, solved.orbit
    elif unfaulted is not None:  # no fault drawn
        mass, orbit = unfaulted.final_mass_kg, "target"
    else:
        mass, orbit = math.nan, LOST
    isp = unfaulted.scenario.vehicle.last_stage.isp_vac_s if unfaulted else math.nan
    return FlightOptimum(seed, mass, isp, "none" if orbit == LOST else "indirect",
                         time.perf_counter() - started, orbit != LOST, "; ".join(messages),
                         orbit)


def episode_optimum(
    spec: ExperimentSpec, nominal: Any, scenario: Scenario, seed: int, wind_method: str = "adjoint"
) -> FlightOptimum:
    """The own optimum of the dispersed episode seeded ``seed`` of ``spec`` (its
    dispersions taken as enabled): ``scenario`` is the nominal one, ``nominal`` its
    indirect optimum."""
    spec = spec.drawing(dispersions=True)
    return solve_flight_optimum(
        nominal, flight_scenario(spec, scenario, seed), seed, wind_method
    )


def cache_folder() -> Path:
    """``$XDG_CACHE_HOME/ascentgym/own_optima`` (default ``~/.cache/ascentgym/own_optima``)."""
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(root) / "ascentgym" / "own_optima"


def save_npz(path: Path, **arrays: Any) -> None:
    """``np.savez`` to ``path`` through a temporary file renamed over it, so that runs
    writing the same cache entry at once, or a kill mid-write, never leave a partial one."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(f".{os.getpid()}.tmp.npz")
    np.savez(temporary, **arrays)
    temporary.replace(path)


def experiment_key(spec: ExperimentSpec, wind_method: str, faulted: bool = False) -> str:
    """A hash of what decides a flight's optimum: the resolved vehicle, mission (less its
    ``[rescue]``, which a flight without a fault never needs) and dispersion spec, the
    solver settings (``wind_method``, the direct mesh) and :data:`CACHE_VERSION`; for
    ``faulted`` episodes the fault spec and the rescue too."""
    mission = spec.mission if faulted else replace(spec.mission, rescue=None)
    parts = [to_dict((spec.vehicle, mission, spec.dispersions)), DIRECT_INTERVALS, wind_method,
             CACHE_VERSION]
    if faulted:
        parts.append(["faulted", to_dict(spec.faults)])
    text = json.dumps(parts, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class OwnOptimumCache:
    """Per-flight optima of one experiment, solved once and kept in
    ``folder / <experiment_key>.json`` (``{seed: FlightOptimum fields}``): of its dispersed
    episodes, or with ``faulted`` of its faulted ones (the dispersions as ``spec`` has
    them)."""

    def __init__(
        self,
        spec: ExperimentSpec,
        folder: Path | None = None,
        wind_method: str = "adjoint",
        faulted: bool = False,
    ) -> None:
        if faulted:
            self.spec = spec.drawing(faults=True)
        else:
            self.spec = spec.drawing(dispersions=True)
        self.wind_method = wind_method
        self.faulted = faulted
        key = experiment_key(self.spec, wind_method, faulted)
        self.path = (folder or cache_folder()) / f"{key}.json"
        self._entries: dict[str, dict[str, Any]] = {}
        if self.path.is_file():
            self._entries = json.loads(self.path.read_text())
        #: Optima solved (not read from the file) by this object, and their wall time, s.
        self.solved = 0
        self.solve_wall_s = 0.0

    def optima(self, nominal: Any, scenario: Scenario, seeds: list[int]) -> list[FlightOptimum]:
        """The optimum of every episode seed (solved and saved if not in the file yet);
        ``scenario`` is the nominal one, ``nominal`` its indirect optimum."""
        missing = [s for s in seeds if str(s) not in self._entries]
        if missing:
            from tqdm import tqdm

            started = time.perf_counter()
            for seed in tqdm(missing, desc="own optima", unit="flight", leave=False):
                if self.faulted:
                    solved = solve_faulted_flight_optimum(nominal, self.spec, scenario, seed)
                else:
                    solved = episode_optimum(self.spec, nominal, scenario, seed, self.wind_method)
                self._entries[str(seed)] = asdict(solved)
                self.solved += 1
                if self.solved % SAVE_EVERY == 0:  # an interrupted run keeps its work
                    self._save()
            self.solve_wall_s += time.perf_counter() - started
            self._save()
        return [FlightOptimum(**self._entries[str(s)]) for s in seeds]

    def known(self, seeds: list[int]) -> dict[int, FlightOptimum]:
        """The optima of those of ``seeds`` that the file already holds."""
        return {s: FlightOptimum(**self._entries[str(s)]) for s in seeds if str(s) in self._entries}

    def add(self, optima: list[FlightOptimum]) -> None:
        """Keep optima solved elsewhere (a Monte Carlo worker) and save the file; their
        solve times count in :attr:`solve_wall_s`."""
        for optimum in optima:
            self._entries[str(optimum.seed)] = asdict(optimum)
            self.solved += 1
            self.solve_wall_s += optimum.solve_time_s
        if optima:
            self._save()

    def _save(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        temporary = self.path.with_suffix(".tmp")
        temporary.write_text(json.dumps(self._entries, indent=1, sort_keys=True) + "\n")
        temporary.replace(self.path)

