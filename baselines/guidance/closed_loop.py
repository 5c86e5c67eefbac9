"""The closed-loop optimum: re-plan the optimum from the flight's state, fly its pitch.

Every ``replan_interval_s`` and at each staging (a group separates or a stage ignites)
the policy solves the maximum-final-mass ascent again from the *true* current state of the
flight, on the *nominal* model: nominal vehicle, air and no wind (the controller does not
know the dispersions; ``model`` replaces that model, e.g. with a draw's own for a DAgger
expert). A re-plan is the indirect method's warm re-solve
(:func:`~ascentgym.baselines.optimal.indirect_ascent.resolve`, from the last indirect
plan); when it fails, or ``method = "direct"``, direct collocation
(:func:`~ascentgym.baselines.optimal.direct.solve_direct_from_state`). Between re-plans it
flies the latest plan's pitch above the local horizontal like
:class:`~.open_loop.OpenLoopOptimum`; yaw is the environment's rule.

A plan must be flyable: :func:`plan_command_range` maps its pitch, along its own states,
into the env's action (``ActionMap.command``, from the horizontal or from the air-relative
flight-path angle). The indirect method cannot bound the pitch: an indirect plan whose
command leaves [-1, 1] (the env would clip it) is refused and the direct method tried,
which plans inside the range (:func:`command_pitch_bounds`, a path constraint at its
nodes and mid-points). A plan outside the range is never flown (the last one is kept).
Each re-plan records its method and its command range. On the default mission indirect
plans leave the range only in the last ~25 s of some dispersed flights (an angle of attack
down to -62 deg against the -60 deg limit). Before the direct method held the range,
both methods' plans were refused there, and the flight flew a plan made up to 23 s before
cutoff to an orbit 5.5-7.2 km eccentric (2 of the 3 misses of 100, air-relative frame);
flying the refused plans clipped was worse (seed 1000009, horizontal frame: 16.7 km off
instead of 5.6 km).

The engine is sensed: at each re-plan the groups burning then take the thrust and mass-flow
scales of the flight's own engines (:func:`sensed_dispersion`: the burning groups' total
vacuum thrust and mass flow, what an accelerometer with the known mass and the mass's rate
give, against the nominal ones), so the plan burns the current stage at its real rate and
for its real duration. The other dispersions (dry mass, drag, density, wind) stay unknown;
the state, mass included, is the flight's. Planning the last stage on its nominal engine
was what made 3 of 100 dispersed flights miss (the last stage 1.6-2.3 % hot: the plan
expected a longer, slower burn, and the flight cut off 5.5-7.2 km eccentric); a law given
its ``model`` (an expert that knows its draw) senses nothing.

The plan's timeline is the nominal one re-anchored on what has been seen: events that
have happened (``Flight.event_done``) sit at their observed times, the rest follow them
by their nominal intervals (:func:`predicted_vehicle`). Each re-plan is warm-started from
the previous plan's pitch history, flown from the current state with the nominal model
to its previous final time (the remainder of the last plan, shifted onto the new start).

Rules that keep re-plans well posed:

* no interval re-plan within ``staging_guard_s`` of a predicted staging (the staging
  re-plan follows it), nor when the plan ends within ``min_horizon_s`` (terminal phase);
* a re-plan that does not converge, plans outside the action range or fails otherwise
  (:data:`~ascentgym.baselines.optimal.errors.SOLVE_FAILURES`: under a thrust loss the
  direct method's guess, flown from the state on the sensed engine, may fall into the
  ground) is counted in
  :attr:`ClosedLoopOptimum.replans` (``converged = False``, with the solver's message)
  and the last plan is flown on;
* after a fault the target may be out of reach: a re-plan that finds no plan to it plans
  to the mission's ``[rescue]`` orbit, if it has one, and from then on the flight aims
  there, its cutoff at that orbit's energy (``Flight.aim``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from ascentgym.baselines.guidance.open_loop import pitch_action
from ascentgym.baselines.optimal.errors import SOLVE_FAILURES, NotConvergedError
from ascentgym.baselines.optimal.phases import timeline_phases
from ascentgym.baselines.optimal.pitch_bounds import PitchBounds
from ascentgym.baselines.optimal.plan import Plan, make_plan
from ascentgym.envs.physics.flight import BURNOUT, IGNITION, SEPARATION
from ascentgym.envs.physics.scenario import rescue_scenario
from ascentgym.envs.physics.vehicle import Dispersion, VehicleModel

if TYPE_CHECKING:
    from ascentgym.envs.task import AscentTask

#: A predicted event that has not happened is at least this far ahead of now, s.
_NOT_YET_S = 1.0
#: A plan's peak dynamic pressure may exceed its limit by this fraction (the direct
#: method holds the limit at its nodes and mid-points only).
_Q_TOLERANCE = 0.01
#: The direct method plans this far inside the env's pitch range, rad (0.06 deg).
_COMMAND_MARGIN_RAD = 1e-3
#: Re-plan methods: the indirect warm re-solve with the direct method as fall-back, or
#: the direct method alone.
METHODS = ("indirect", "direct")


@dataclass(frozen=True)
class Replan:
    """One re-plan: when (s), why, whether IPOPT converged, wall and process CPU time (s)
    of building the guess and the NLP and solving it, IPOPT iterations, the plan's final
    mass (kg)."""

    time_s: float
    trigger: str  #: "start", "staging" or "interval"
    converged: bool
    wall_s: float
    cpu_s: float
    iterations: int
    final_mass_kg: float
    message: str = ""
    method: str = "direct"  #: the method of the plan flown from here ("indirect"/"direct")
    #: Lowest and highest action command of the plan along its states (inside [-1, 1]:
    #: the env flies it unclipped).
    command_range: tuple[float, float] = (math.nan, math.nan)


def command_pitch_bounds(task: AscentTask) -> PitchBounds:
    """The env's action range as the direct method's pitch bounds, ``_COMMAND_MARGIN_RAD``
    inside it (IPOPT holds a bound to its tolerance, the range check to 1e-9)."""
    actions = task.actions
    return PitchBounds(
        actions.pitch_min_rad + _COMMAND_MARGIN_RAD,
        actions.pitch_max_rad - _COMMAND_MARGIN_RAD,
        actions.relative_to_air,
    )


def plan_command_range(task: AscentTask, plan: Plan, start_s: float) -> tuple[float, float]:
    """Lowest and highest action command (before clipping) of ``plan``'s pitch from
    ``start_s`` on, each sample measured from the env's pitch reference at the plan's own
    state there (the horizontal, or the air-relative flight-path angle on the nominal
    air)."""
    ahead = plan.times_s >= start_s - 1e-9
    states, pitch = plan.states[ahead], plan.pitch_rad[ahead]
    if not ahead.any():
        return math.nan, math.nan
    reference = 0.0
    if task.actions.relative_to_air:
        reference = _air_flight_path_angle(task, states)
    commands = np.asarray(task.actions.command(pitch, reference), dtype=float)
    return float(commands.min()), float(commands.max())


def _air_flight_path_angle(task: AscentTask, states: np.ndarray) -> np.ndarray:
    """Flight-path angle (rad) of the velocity relative to the nominal air at each state
    (k, 7): the env's own :meth:`Flight.air_flight_path_angle` on a batch of them."""
    from ascentgym.envs.physics.backend import ARRAY
    from ascentgym.envs.physics.flight import Flight

    scenario = task.scenario
    batch = Flight(scenario, ARRAY)
    batch.start([scenario.vehicle] * len(states))
    batch.y = np.asfortranarray(states)
    return batch.air_flight_path_angle()


def planning_q_limit_pa(limit_pa: float, margin: float, flown_q_pa: float) -> float:
    """The dynamic-pressure limit a re-plan holds, Pa: ``margin`` x the mission's
    ``limit_pa``, or just above the q flown now when the flight is already past that (a
    plan that must start below a limit the flight is over has no solution), never above
    the limit itself."""
    return max(margin * limit_pa, min(flown_q_pa * (1.0 + _Q_TOLERANCE), limit_pa))


def sensed_dispersion(nominal: VehicleModel, flight: Any, known: Dispersion) -> Dispersion:
    """``known`` with the thrust and Isp scales of the groups burning in the (scalar)
    ``flight`` replaced by what is sensed of them: the ratio of their total mass flow to the
    nominal (the thrust scale, which scales the flow) and of their total vacuum thrust to
    the nominal, over that (the Isp scale). Groups not burning keep ``known``'s scales."""
    params = flight.params
    burning = [
        g
        for g, group in enumerate(nominal.groups)
        if float(params.active[g]) > 0.0 and group.mass_flow_kg_s > 0.0
    ]
    n = len(nominal.groups)
    thrust_scales = list(known.thrust or (1.0,) * n)
    isp_scales = list(known.isp or (1.0,) * n)
    if burning:
        flow = sum(float(params.mass_flow_kg_s[g]) for g in burning) / sum(
            nominal.groups[g].mass_flow_kg_s for g in burning
        )
        thrust = sum(float(params.thrust_vac_n[g]) for g in burning) / sum(
            nominal.groups[g].thrust_vac_n for g in burning
        )
        for g in burning:
            thrust_scales[g], isp_scales[g] = flow, thrust / flow
    return replace(known, thrust=tuple(thrust_scales), isp=tuple(isp_scales))


def predicted_vehicle(nominal: VehicleModel, flight: Any) -> VehicleModel:
    """The nominal vehicle with its timeline re-anchored on a (scalar) flight's observed
    events: a happened ignition, burnout or separation at its observed time; one still to
    come at its nominal interval after the event it follows (a stage's ignition after the
    previous stage's separation, a burnout after the ignition, a separation after the
    burnout), and at least 1 s from now."""
    t = float(flight.t)
    index = {(ev.kind, ev.group): e for e, ev in enumerate(flight.time_events)}

    def when(kind: str, group: int, predicted: float) -> float:
        e = index[(kind, group)]
        if flight.event_done[e]:
            return float(flight.event_time[e])
        return max(predicted, t + _NOT_YET_S)

    groups = []
    previous_stage: tuple[Any, float] | None = None  # (nominal group, predicted separation)
    for g, group in enumerate(nominal.groups):
        ignition = group.ignition_time_s
        if group.is_stage and previous_stage is not None:
            before, separated = previous_stage
            ignition = separated + (group.ignition_time_s - before.separation_time_s)
        ignition = when(IGNITION, g, ignition)
        burnout = when(BURNOUT, g, ignition + group.burn_time_s)
        separation = group.separation_time_s
        if math.isfinite(separation):
            separation = when(SEPARATION, g, burnout + separation - group.burnout_time_s)
        groups.append(
            replace(
                group,
                ignition_time_s=ignition,
                burn_time_s=burnout - ignition,
                separation_time_s=separation,
            )
        )
        if group.is_stage:
            previous_stage = (group, separation)
    return replace(nominal, groups=tuple(groups))


@dataclass
class ClosedLoopOptimum:
    """Re-plans the optimum every ``replan_interval_s`` (s) and at each staging.

    ``initial`` is the nominal optimum (anything with ``times_s``, ``states``,
    ``directions`` and ``final_time_s``, e.g. an :class:`~..optimal.optimum.Optimum`);
    without it, :meth:`reset` solves it once per scenario. Re-plans use
    ``intervals_per_phase`` collocation intervals and at most ``max_iterations`` IPOPT
    iterations. :attr:`replans` lists the re-plans of the current episode.
    """

    replan_interval_s: float = 30.0
    initial: Any = None
    intervals_per_phase: int = 10
    max_iterations: int = 150
    min_horizon_s: float = 4.0
    staging_guard_s: float = 5.0
    method: str = "indirect"
    #: Plans keep the dynamic pressure on the nominal air below this fraction of the
    #: mission's limit: the flown air is a dispersed draw (density and drag 5 % at 1
    #: sigma), and the nominal optimum peaks at 91 of 100 kPa. An indirect plan (its
    #: costates carry no q limit) above it is refused; the direct method then plans with
    #: the limit at this fraction. 1: the limit itself.
    q_margin: float = 0.85
    #: The scenario it plans on; None: the task's own (the nominal model). A DAgger expert
    #: that knows its flight's draw plans on that draw in calm air (agents.imitation).
    model: Any = None
    #: Whether the direct method plans inside the env's pitch range (a path constraint);
    #: False: it plans unbounded, and a plan outside the range is refused like an
    #: indirect one.
    bounded_direct: bool = True
    #: After this many failed re-plans in a row it stops re-planning and flies its last
    #: plan to the end (from such a state no plan is found again); None: it never stops.
    max_failed_replans: int | None = None
    #: When a re-plan finds no plan to the target and the mission has a ``[rescue]``, plan
    #: to the rescue orbit (circular at its altitude in the target plane, as the optimum
    #: after a fault does, :mod:`~ascentgym.baselines.optimal.faulted`), aim the engine's
    #: cutoff at its energy and fly on to it; False: keep to the target.
    rescue: bool = True
    name: str = "optimal_closed_loop"
    replans: list[Replan] = field(default_factory=list, init=False)
    #: When this episode turned to the rescue orbit (s after lift-off; None: it did not).
    aborted_s: float | None = field(default=None, init=False)
    #: The rescue scenario once turned to it.
    _aimed: Any = field(default=None, init=False, repr=False)
    #: The mission's rescue orbit as a scenario (None without one), built with the nominal.
    _rescue: Any = field(default=None, init=False, repr=False)
    _scenario: Any = field(default=None, init=False, repr=False)
    _nominal: Plan | None = field(default=None, init=False, repr=False)
    _nominal_shooting: Any = field(default=None, init=False, repr=False)
    _shooting: Any = field(default=None, init=False, repr=False)
    _plan: Plan | None = field(default=None, init=False, repr=False)
    _last_replan_s: float = field(default=-math.inf, init=False, repr=False)
    _events_seen: int = field(default=0, init=False, repr=False)
    _pitch_bounds: PitchBounds | None = field(default=None, init=False, repr=False)
    #: What has been sensed of the engines so far, and the vehicle it makes.
    _sensed: Dispersion = field(default_factory=Dispersion, init=False, repr=False)
    _vehicle: VehicleModel | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.replan_interval_s > 0:
            raise ValueError(f"replan_interval_s must be > 0 s, got {self.replan_interval_s}")
        if self.intervals_per_phase < 2:
            raise ValueError(f"intervals_per_phase must be >= 2, got {self.intervals_per_phase}")
        if self.max_failed_replans is not None and self.max_failed_replans < 1:
            raise ValueError(f"max_failed_replans must be >= 1, got {self.max_failed_replans}")
        if not 0.0 < self.q_margin <= 1.0:
            raise ValueError(f"q_margin must be in (0, 1], got {self.q_margin}")
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {self.method!r}")

    # ------------------------------------------------------------------ episodes
    def reset(self, task: AscentTask) -> None:
        scenario = task.scenario if self.model is None else self.model
        if self._nominal is None or scenario is not self._scenario:
            self._scenario = scenario
            initial = self.initial
            shooting = initial if hasattr(initial, "problem") else None
            if shooting is None and self.method == "indirect":
                from ascentgym.baselines.optimal.indirect_ascent import solve_indirect

                shooting = solve_indirect(scenario)
            if initial is None:
                if shooting is None:
                    from ascentgym.baselines.optimal.direct import solve_direct

                    initial = solve_direct(scenario)
                else:
                    initial = shooting
            self._nominal = make_plan(scenario, initial)
            self._nominal_shooting = shooting
            self._rescue = rescue_scenario(scenario) if self.rescue else None
        self._plan = self._nominal
        self._shooting = self._nominal_shooting
        self.replans = []
        self._last_replan_s = -math.inf
        self._events_seen = self._staging_count(task.flight)
        self._pitch_bounds = command_pitch_bounds(task) if self.bounded_direct else None
        self._sensed = Dispersion()
        self._vehicle = self._scenario.vehicle
        self.aborted_s, self._aimed = None, None

    def action(self, observation: np.ndarray, task: AscentTask) -> np.ndarray:
        trigger = self._trigger(task.flight)
        if trigger is not None:
            self._replan(task, trigger)
        return pitch_action(task, self._plan.times_s, self._plan.pitch_rad)

    # ------------------------------------------------------------------ figures
    @property
    def failures(self) -> int:
        """Re-plans of this episode that did not converge."""
        return sum(not r.converged for r in self.replans)

    # ------------------------------------------------------------------ re-planning
    @staticmethod
    def _staging_count(flight: Any) -> int:
        """Separations and ignitions after lift-off that have happened."""
        return sum(
            bool(flight.event_done[e])
            for e, ev in enumerate(flight.time_events)
            if ev.kind == SEPARATION or (ev.kind == IGNITION and flight.event_time[e] > 0.0)
        )

    def _trigger(self, flight: Any) -> str | None:
        if flight.rising or flight.cut_off or flight.crashed:
            return None
        given_up = self.max_failed_replans
        if given_up is not None and len(self.replans) >= given_up:
            if not any(r.converged for r in self.replans[-given_up:]):
                return None
        t = float(flight.t)
        staged = self._staging_count(flight)
        if staged != self._events_seen:
            self._events_seen = staged
            return "staging"
        horizon = self._plan.final_time_s - t
        if horizon < self.min_horizon_s:
            return None
        if not self.replans:
            return "start"
        # Every replan_interval_s; near the end, whenever half the horizon has gone.
        previous_horizon = self._plan.final_time_s - self._last_replan_s
        interval = min(self.replan_interval_s, 0.5 * previous_horizon)
        if t - self._last_replan_s < interval - 1e-9:
            return None
        vehicle = predicted_vehicle(self._vehicle, flight)
        upcoming = [
            time_s
            for g in vehicle.groups
            for time_s in (g.ignition_time_s, g.separation_time_s)
            if time_s > t
        ]
        if upcoming and min(upcoming) - t < self.staging_guard_s:
            return None
        return "interval"

    def _replan(self, task: AscentTask, trigger: str) -> None:
        """A plan from the flight's state: indirect (warm), else direct; kept only if it
        converged and stays inside the action range."""
        started, started_cpu = time.perf_counter(), time.process_time()
        flight = task.flight
        t0 = float(flight.t)
        limit_pa = planning_q_limit_pa(
            self._scenario.max_dynamic_pressure_pa, self.q_margin, float(flight.dynamic_pressure)
        )
        if self.model is None:
            sensed = sensed_dispersion(self._scenario.vehicle, flight, self._sensed)
            if sensed != self._sensed:
                self._sensed = sensed
                self._vehicle = self._scenario.vehicle_with(sensed)
        vehicle = predicted_vehicle(self._vehicle, flight)
        aimed = self._scenario if self._aimed is None else self._aimed
        planning = replace(aimed, vehicle=vehicle, max_dynamic_pressure_pa=limit_pa)
        self._last_replan_s = t0
        failures: list[tuple[str, int]] = []  # (reason, iterations) of each method tried
        made = self._plan_to(task, planning, limit_pa, failures)
        if made is None and self._rescue is not None and self._aimed is None:
            planning = replace(self._rescue, vehicle=vehicle, max_dynamic_pressure_pa=limit_pa)
            made = self._plan_to(task, planning, limit_pa, failures, "rescue: ")
            if made is not None:
                self._aimed, self.aborted_s = self._rescue, t0
                flight.aim(self._rescue.target_energy)
        wall, cpu = time.perf_counter() - started, time.process_time() - started_cpu
        message = "; ".join(reason for reason, _ in failures)
        if made is None:
            last = failures[-1][1] if failures else -1
            self.replans.append(Replan(t0, trigger, False, wall, cpu, last, math.nan, message))
            return
        method, solution, plan, solved_in, command_range = made
        if method == "indirect":
            self._shooting = solution
        self._plan = plan
        self.replans.append(
            Replan(
                t0,
                trigger,
                True,
                wall,
                cpu,
                solved_in,
                solution.final_mass_kg,
                message,
                method,
                command_range,
            )
        )

    def _plan_to(
        self,
        task: AscentTask,
        planning: Any,
        limit_pa: float,
        failures: list[tuple[str, int]],
        label: str = "",
    ) -> tuple[str, Any, Plan, int, tuple[float, float]] | None:
        """A plan on ``planning`` from the flight's state: indirect (warm), else direct;
        kept only if it converged, keeps below ``limit_pa`` (Pa) and stays inside the
        action range. Returns (method, solution, plan, iterations, command range), or
        None with each method's reason (``label`` first) and iterations (-1 when the
        solver gave none) appended to ``failures``."""
        flight, t0 = task.flight, float(task.flight.t)
        for method in ("indirect", "direct") if self.method == "indirect" else ("direct",):
            try:
                solution, solved_in = getattr(self, f"_{method}")(planning, flight)
                plan = make_plan(planning, solution)  # e.g. a mass that ends below zero
            except SOLVE_FAILURES as error:  # e.g. a direct guess flown into the ground
                failures.append((f"{label}{method}: {error}", getattr(error, "iterations", -1)))
                continue
            if plan.peak_dynamic_pressure_pa > limit_pa * (1.0 + _Q_TOLERANCE):
                peak_kpa = plan.peak_dynamic_pressure_pa / 1e3
                peak = f"the plan peaks at {peak_kpa:.1f} kPa"
                failures.append((f"{label}{method}: {peak}", solved_in))
                continue
            low, high = plan_command_range(task, plan, t0)
            if low < -1.0 - 1e-9 or high > 1.0 + 1e-9:
                span = f"the plan's command spans [{low:.3f}, {high:.3f}]"
                failures.append((f"{label}{method}: {span}", solved_in))
                continue
            return method, solution, plan, solved_in, (low, high)
        return None

    def _indirect(self, planning: Any, flight: Any) -> tuple[Any, int]:
        """The indirect warm re-solve from the last indirect plan; Newton's iterations."""
        from ascentgym.baselines.optimal.indirect_ascent import resolve

        if self._shooting is None:
            raise NotConvergedError("no indirect plan to start from", np.zeros(1), np.zeros(0))
        t0 = float(flight.t)
        state = np.array(flight.y, dtype=float)
        # resolve() takes the state before a separation at t0 (its first arc drops it).
        state[6] += timeline_phases(planning.vehicle, t0)[0].mass_drop_kg
        solution = resolve(replace(self._shooting, scenario=planning), t0, state)
        return solution, len(solution.newton.history)

    def _direct(self, planning: Any, flight: Any) -> tuple[Any, int]:
        """Direct collocation on ``intervals_per_phase``, warm from the flown plan's pitch,
        inside the env's pitch range."""
        from ascentgym.baselines.optimal.direct import (
            solve_direct_from_state,  # CasADi: the optional extra
        )

        t0 = float(flight.t)
        phases = timeline_phases(planning.vehicle, t0)
        phases[0] = replace(phases[0], mass_drop_kg=0.0)  # the state is after it
        previous = self._plan

        def guess_pitch(t: float) -> float:
            return float(np.interp(t, previous.times_s, previous.pitch_rad))

        solution = solve_direct_from_state(
            planning,
            np.array(flight.y, dtype=float),
            phases,
            self.intervals_per_phase,
            guess_pitch,
            previous.final_time_s - phases[-1].start_s,
            self.max_iterations,
            self._pitch_bounds,
        )
        return solution, solution.iterations
