"""Powered Explicit Guidance as a guidance law: a pitch programme through the air, PEG above.

As the Shuttle and Atlas-Centaur fly it (McHenry, Brand, Long, Cockrell, Thibodeau, "Space
Shuttle ascent guidance, navigation, and control", J. Astronaut. Sci. 27(1), 1979): a
pre-set pitch programme through the atmosphere (here a classic programme of
:mod:`.programme_laws`, tuned for PEG by :func:`.peg_tuning.tuned_peg`), then, once the first
stage has separated, the closed-loop PEG cycle of :mod:`.peg_cycle` every control step
until cutoff. In the last ``terminal_s`` seconds of ``t_go`` the position is no longer
steered (the turning rate the range constraint asks grows without bound as ``t_go`` goes
to zero): the thrust points along the velocity to be gained.

What PEG knows: the flight's position, velocity, mass and time (navigation), the nominal
stage data (vacuum thrust, Isp, masses, the timeline re-anchored on the staging events seen
so far, :func:`~.closed_loop.predicted_vehicle`) and the mission's target: the radius,
speed and flight-path angle of the insertion (a perigee insertion), and the plane. A
circular target leaves the node free, so the plane is the one of the target inclination
through the present position, the plane the environment's yaw rule flies (a plane fixed
where PEG engages misses the default orbit by 387 km); PEG commands
the pitch, the angle of its thrust direction above the local horizontal, and the yaw is
the environment's rule. The engine is cut by the environment at the target energy, or at
the rescue orbit's after an abort (below).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from ascentgym.baselines.guidance.closed_loop import predicted_vehicle
from ascentgym.baselines.guidance.peg_cycle import (
    PegSolution,
    PegTarget,
    converge,
    first_guess,
    peg_cycle,
)
from ascentgym.baselines.guidance.peg_integrals import burn_arcs
from ascentgym.baselines.guidance.programme_base import PitchProgramme
from ascentgym.baselines.guidance.programme_laws import LinearTangent
from ascentgym.envs.physics.backend import SCALAR
from ascentgym.envs.physics.orbit import raan_through_site, target_plane_normal
from ascentgym.envs.physics.scenario import HorizontalTarget, rescue_scenario

if TYPE_CHECKING:
    from ascentgym.envs.physics.scenario import Scenario
    from ascentgym.envs.task import AscentTask


def peg_target(scenario: Scenario) -> PegTarget:
    """The insertion PEG flies to: a circular orbit's radius and circular speed, a
    five-element orbit's perigee (radius and speed there), a flat-body horizontal target's
    altitude and speed; flight-path angle zero in each, plane from the scenario."""
    normal = np.asarray(scenario.target_normal, dtype=float)
    target = scenario.target
    if isinstance(target, HorizontalTarget):
        up = np.array(scenario.body.up(0.0, 0.0, 0.0, SCALAR), dtype=float)
        return PegTarget(target.altitude_m, target.horizontal_speed_mps, 0.0, normal, up)
    a, e, mu = scenario.target_semi_major_axis_m, scenario.target_eccentricity, scenario.mu
    perigee = a * (1.0 - e)
    return PegTarget(perigee, math.sqrt(mu * (1.0 + e) / perigee), 0.0, normal)


@dataclass(frozen=True)
class PegCall:
    """One guidance call under PEG: time (s), time to go (s), whether its cycle converged,
    the cycles it ran (more on the first call) and its wall time (s)."""

    time_s: float
    tgo_s: float
    converged: bool
    cycles: int
    wall_s: float


@dataclass
class PoweredExplicitGuidance:
    """``atmospheric`` (a pitch programme) until core stage ``engage_stage`` (0 = first) is
    the lowest attached, then PEG. A cycle has converged when its time to go agrees with
    the last one's within ``tolerance_s`` (s); PEG's first call cycles up to
    ``max_start_cycles`` times, later calls once. :attr:`calls` records this episode's PEG
    calls.

    Abort to orbit: once ``abort_after_cycles`` converged cycles in a row find the velocity
    to be gained beyond what the stages left can give by more than ``abort_shortfall`` of
    it (the target is out of reach, after a fault), PEG retargets the mission's
    ``[rescue]`` orbit, circular at its altitude in the same plane
    (:func:`~ascentgym.envs.physics.scenario.rescue_scenario`), and has the engine cut at
    that orbit's energy (:meth:`~ascentgym.envs.physics.flight.Flight.aim`), as the
    Shuttle's abort-to-orbit retargets its guidance; 0, or a mission without a rescue,
    never aborts. A cycle that is not capable burns every arc, so its time to go agrees
    with the last one's by construction and its velocity to go can drift far from the
    truth: before aborting, PEG cycles afresh from the state (as on its first call), and
    flies that solution on if it is not short. That is not always enough: PEG's velocity
    to go in stage 2 is a few per cent rough, and boosters that do not ignite leave it only
    2.2 % short; with a rescue given, 2 of 100 dispersed flights without a fault (seeds
    1,000,036 and 1,000,085) abort at 206 s that reach the target without (with 76 kg of
    propellant to spare)."""

    atmospheric: PitchProgramme = field(default_factory=LinearTangent)
    engage_stage: int = 1
    tolerance_s: float = 0.01
    max_start_cycles: int = 50
    terminal_s: float = 5.0
    abort_after_cycles: int = 3
    abort_shortfall: float = 0.03
    name: str = "peg"
    calls: list[PegCall] = field(default_factory=list, init=False)
    #: When PEG aborted to the rescue orbit (s after lift-off; ``None``: it did not).
    aborted_s: float | None = field(default=None, init=False)
    _solution: PegSolution | None = field(default=None, init=False, repr=False)
    _target: PegTarget | None = field(default=None, init=False, repr=False)
    _events_seen: int = field(default=0, init=False, repr=False)
    _short_cycles: int = field(default=0, init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.tolerance_s > 0:
            raise ValueError(f"tolerance_s must be > 0 s, got {self.tolerance_s}")
        if not self.abort_shortfall >= 0:
            raise ValueError(f"abort_shortfall must be >= 0, got {self.abort_shortfall}")
        if self.abort_after_cycles < 0:
            raise ValueError(f"abort_after_cycles must be >= 0, got {self.abort_after_cycles}")
        if self.engage_stage < 1:
            raise ValueError(
                f"engage_stage must be >= 1 (PEG flies the upper stages), got {self.engage_stage}"
            )

    def reset(self, task: AscentTask) -> None:
        self.atmospheric.reset(task)
        self.calls = []
        self.aborted_s = None
        self._solution = None
        self._target = peg_target(task.scenario)
        self._short_cycles = 0

    def engaged(self, task: AscentTask) -> bool:
        flight = task.flight
        return not flight.rising and int(flight.stage_index) >= self.engage_stage

    def action(self, observation: np.ndarray, task: AscentTask) -> np.ndarray:
        if not self.engaged(task):
            return self.atmospheric.action(observation, task)
        return task.action_for_pitch(self.pitch_rad(task))

    def pitch_rad(self, task: AscentTask) -> float:
        """PEG's pitch command now (rad above the local horizontal), after one cycle."""
        started = time.perf_counter()
        flight, scenario = task.flight, task.scenario
        t = float(flight.t)
        r, v = flight.y[:3].astype(float), flight.y[3:6].astype(float)
        events = sum(bool(done) for done in flight.event_done)
        vehicle = predicted_vehicle(scenario.vehicle, flight)
        arcs = burn_arcs(vehicle, t, float(flight.y[6]))
        target = self._plane_through(scenario, r)
        solution, cycles = self._solve(task, target, arcs, events, r, v)
        if self._out_of_reach(solution):
            self._solution = None  # cycled afresh from the state
            solution, cycles = self._solve(task, target, arcs, events, r, v)
            self._short_cycles = 0
            if self._short(solution) and self._abort(task):
                self._solution = None
                target = self._plane_through(scenario, r)
                solution, cycles = self._solve(task, target, arcs, events, r, v)
        self._solution, self._events_seen = solution, events
        # The command is held over the control step: the law's direction at its middle,
        # as an angle above the horizontal in the target plane (the yaw is the env's).
        up = np.array(scenario.body.up(*r.tolist(), SCALAR))
        direction = solution.direction(t + 0.5 * task.dt)
        pitch = math.atan2(float(direction @ up), float(direction @ target.downrange(r)))
        self.calls.append(
            PegCall(
                t,
                solution.tgo_s,
                solution.converged,
                cycles,
                time.perf_counter() - started,
            )
        )
        return pitch

    def _solve(
        self,
        task: AscentTask,
        target: PegTarget,
        arcs: list,
        events: int,
        r: np.ndarray,
        v: np.ndarray,
    ) -> tuple[PegSolution, int]:
        """This call's PEG solution for ``target`` at ``(r, v)`` (m, m/s) and the cycles
        it took: cycled to convergence on the first call, one cycle from the last solution
        after."""
        scenario, t = task.scenario, float(task.flight.t)
        previous = self._solution
        if previous is None:
            start = first_guess(scenario.body, target, arcs, t, r, v)
            solution, cycles = converge(
                start, scenario.body, target, arcs, self.tolerance_s, self.max_start_cycles
            )
        else:
            terminal = previous.tgo_s - (t - previous.time_s) <= self.terminal_s
            solution = peg_cycle(
                previous,
                scenario.body,
                target,
                arcs,
                t,
                r,
                v,
                self.tolerance_s,
                position_control=not terminal,
                thrust_sensed=events == self._events_seen,
            )
            cycles = 1
        return solution, cycles

    def _short(self, solution: PegSolution) -> bool:
        """The converged ``solution`` falls short of its velocity to be gained by more than
        ``abort_shortfall`` of it."""
        speed_to_go = float(np.linalg.norm(solution.vgo))
        return solution.converged and solution.shortfall_mps > self.abort_shortfall * speed_to_go

    def _out_of_reach(self, solution: PegSolution) -> bool:
        """True once ``abort_after_cycles`` converged cycles in a row fell short of their
        velocity to be gained by more than ``abort_shortfall`` of it (an unconverged cycle
        neither counts nor resets)."""
        if solution.converged:
            self._short_cycles = self._short_cycles + 1 if self._short(solution) else 0
        return bool(self.abort_after_cycles) and self._short_cycles >= self.abort_after_cycles

    def _abort(self, task: AscentTask) -> bool:
        """Retarget the rescue orbit and aim the cutoff at its energy; False when there is
        none to go to (no ``[rescue]``, or already aborted)."""
        rescue = rescue_scenario(task.scenario)
        if rescue is None or self.aborted_s is not None:
            return False
        self.aborted_s = float(task.flight.t)
        self._target = peg_target(rescue)
        task.flight.aim(rescue.target_energy)
        return True

    def _plane_through(self, scenario: Scenario, position_m: np.ndarray) -> PegTarget:
        """The target with the plane the environment flies: for a circular target on a
        round body, the target inclination through ``position_m`` (node free)."""
        target = self._target
        assert target is not None
        node_free = scenario.mission_spec.target.kind == "circular"
        if target.flat_up is not None or not node_free:
            return target
        inclination = scenario.target_inclination_rad
        ascending = scenario.mission_spec.target.ascending
        # A plane reaches latitudes up to min(i, pi - i): above, the one at its vertex.
        x, y, z = position_m
        highest = min(inclination, math.pi - inclination)
        latitude = max(-highest, min(highest, math.atan2(z, math.hypot(x, y))))
        longitude = math.atan2(y, x)
        point = np.array(
            [
                math.cos(latitude) * math.cos(longitude),
                math.cos(latitude) * math.sin(longitude),
                math.sin(latitude),
            ]
        )
        raan = raan_through_site(point, inclination, ascending=ascending)
        return replace(target, normal=target_plane_normal(inclination, raan))
