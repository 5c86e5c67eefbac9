"""Direct collocation of the optimal ascent with CasADi and IPOPT (optional extra ``[optimal]``).

Hermite–Simpson collocation, separated form (Betts, *Practical Methods for Optimal Control*,
2nd ed., sec. 4.6.5), on every phase of the vehicle's timeline
(:func:`~ascentgym.baselines.optimal.phases.timeline_phases`). The right-hand side is the
environment's own :meth:`AscentDynamics.derivatives`, built symbolically through
:data:`~ascentgym.baselines.optimal.casadi_ops.CASADI`. Unknowns: states and unit thrust
directions at the nodes and mid-points, and the duration of the last phase. States are
continuous across phases except for the mass, which drops by the separated dry masses.

Every phase is cut at the thrust-table breakpoints (:func:`~.phases.split_at_kinks`), so no
interval straddles a kink of the thrust and the flow; the timeline phase's intervals are
shared among its pieces by duration.

Target: an orbit (five classical elements with the true anomaly free, or a circular one)
or, over a flat body, a horizontal burnout, as the smooth equations of
:mod:`~ascentgym.baselines.optimal.targets`. Objective: the final mass to an orbit, the
final time to a horizontal burnout (the flat-body benchmarks, whose stages may have no mass
flow). Path constraints: above the body's surface (or the start's altitude, if lower) and
under the mission's dynamic-pressure limit, and optionally (:class:`PitchBounds`, from a
state) the thrust's pitch inside a guidance law's command range; in a coast (nothing
burning) the body axis
follows the relative wind, so the lift model is not flown at large angles. Coasts between
stages may be free (``free_coasts``): their durations join the unknowns, and the timeline
after each moves with it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from ascentgym.baselines.optimal.budget import flight_history_and_budget
from ascentgym.baselines.optimal.casadi_ops import CASADI, ca, symbolic_scenario
from ascentgym.baselines.optimal.errors import NotConvergedError
from ascentgym.baselines.optimal.indirect import horizontal_time_guess_s
from ascentgym.baselines.optimal.phases import (
    Phase,
    burning_params,
    check_free_coast,
    optimisation_start,
    split_at_kinks,
    starts_in_orbit,
    thrust_kinks,
    timeline_phases,
)
from ascentgym.baselines.optimal.pitch_bounds import PitchBounds
from ascentgym.baselines.optimal.targets import terminal_target
from ascentgym.envs.physics.backend import SCALAR
from ascentgym.envs.physics.dynamics import AscentDynamics
from ascentgym.envs.physics.flight import Flight, Steering
from ascentgym.envs.physics.integrators import rk4_step
from ascentgym.envs.physics.scenario import HorizontalTarget, Scenario


@dataclass(frozen=True)
class DirectSolution:
    """Collocation result at the nodes and mid-points of every phase, in time order (each
    phase's first point repeats the instant of the last one's end, before the mass drop):
    times (s), states (k, 7) in SI units, unit thrust directions (k, 3). ``solve_time_s`` is
    the whole solve's wall time, of which ``build_time_s`` built the NLPs and
    ``nlp_time_s`` ran IPOPT; ``coasts_s`` are the coast durations (optimised when free)."""

    final_time_s: float
    times_s: np.ndarray
    states: np.ndarray
    directions: np.ndarray
    solve_time_s: float
    iterations: int
    constraint_violation: float
    build_time_s: float = 0.0
    nlp_time_s: float = 0.0
    coasts_s: tuple[float, ...] = ()
    coast_sensitivities_kg_s: tuple[float, ...] = ()

    @property
    def final_mass_kg(self) -> float:
        return float(self.states[-1, 6])


@dataclass
class _Clock:
    """Wall seconds spent building NLPs and in IPOPT, over every NLP of a solve."""

    build_s: float = 0.0
    nlp_s: float = 0.0


def _interleave(nodes: np.ndarray, mids: np.ndarray) -> np.ndarray:
    """Rows node 0, mid 0, node 1, ..., node n."""
    out = np.empty((len(nodes) + len(mids), nodes.shape[1]))
    out[0::2], out[1::2] = nodes, mids
    return out


def _violation(opti: ca.Opti, value) -> float:
    """Largest distance of a constraint from its bounds (scaled units)."""
    g = np.asarray(value(opti.g)).ravel()
    low = np.asarray(value(opti.lbg)).ravel()
    high = np.asarray(value(opti.ubg)).ravel()
    return float(np.max(np.maximum(np.maximum(low - g, g - high), 0.0), initial=0.0))


#: The guess flies the last phase for this fraction of its longest duration.
_LAST_PHASE_GUESS = 0.95
#: Intervals per phase of the first, coarse mesh.
_COARSE_INTERVALS = 10
#: Mass ratio of a burn above which its mesh is graded in ln(m) (:meth:`_Mesh.fractions`):
#: the flat-Earth SSTO (ratio 94) misses its target speed by 150 m/s on 20 even intervals
#: and meets the indirect optimum's t_f to 1e-4 s on 20 graded ones; below ratio 5 (every
#: stage of the default mission and of Delta III) the even mesh is within grams of the
#: indirect optimum, and IPOPT converges less surely on the graded one.
_GRADED_MASS_RATIO = 5.0
#: IPOPT's barrier parameter. From a flown guess: adaptive (the coarse mesh of the default
#: mission and of the Pegasus air launch converge so, the default mission's in 13 iterations
#: against 143-272 with the monotone one); where adaptive fails (the Pegasus ground launch)
#: monotone; from a coarser solution, monotone from a small barrier (the start is near the
#: optimum).
_BARRIER = {
    "adaptive": {"mu_strategy": "adaptive"},
    "monotone": {"mu_strategy": "monotone"},
    "warm": {"mu_strategy": "monotone", "mu_init": 1e-6},
}
#: Fewest intervals of a piece of a phase cut at a thrust kink.
_FEWEST_INTERVALS = 2


@dataclass(frozen=True)
class _Mesh:
    """The pieces of a timeline cut at the thrust kinks and the intervals of each."""

    phases: list[Phase]
    counts: list[int]

    @classmethod
    def of(cls, scenario: Scenario, timeline: list[Phase], n: int) -> _Mesh:
        """``n`` intervals per timeline phase, shared among its pieces by duration."""
        kinks = thrust_kinks(scenario.vehicle)
        phases, counts = [], []
        for phase in timeline:
            pieces = split_at_kinks([phase], kinks)
            phases += pieces
            if len(pieces) == 1:
                counts.append(n)
                continue
            counts += [
                max(_FEWEST_INTERVALS, round(n * piece.duration_s / phase.duration_s))
                for piece in pieces
            ]
        return cls(phases, counts)

    def fractions(
        self, scenario: Scenario, y0: np.ndarray, last_duration_s: float
    ) -> list[np.ndarray]:
        """Where the 2n+1 nodes and mid-points of each phase lie, as fractions of its
        duration: equally spaced in ln(m) on a burn whose mass falls more than
        :data:`_GRADED_MASS_RATIO`-fold (each interval gains the same delta-v, so a stage
        burnt nearly empty, whose acceleration grows a hundredfold, is meshed densely
        where it accelerates most), evenly in time otherwise. The masses
        are estimated from ``y0`` and the mean flow of each phase, the last one lasting
        ``last_duration_s``; a mid-point lies halfway in time between its nodes."""
        dynamics = AscentDynamics.for_scenario(scenario)
        mass = float(y0[6])
        out = []
        for index, (phase, n) in enumerate(zip(self.phases, self.counts, strict=True)):
            duration = last_duration_s if index == len(self.phases) - 1 else phase.duration_s
            mass -= phase.mass_drop_kg if index else 0.0
            params = burning_params(scenario.vehicle, phase.burning)
            flow = 0.5 * sum(
                float(dynamics.thrust_and_flow(t, 0.0, params, SCALAR)[1])
                for t in (phase.start_s, phase.start_s + duration)
            )
            burnt = min(flow * duration / mass, 1.0 - 1e-9) if mass > 0.0 else 0.0
            k = np.arange(n + 1) / n
            graded = burnt > 1.0 - 1.0 / _GRADED_MASS_RATIO
            nodes = (1.0 - (1.0 - burnt) ** k) / burnt if graded else k
            both = np.empty(2 * n + 1)
            both[0::2], both[1::2] = nodes, 0.5 * (nodes[1:] + nodes[:-1])
            out.append(both)
            mass -= flow * duration
        return out

    def coasts(self) -> list[int]:
        """Indices of the coasts between burns (not the last phase)."""
        return [i for i, phase in enumerate(self.phases[:-1]) if not phase.burning]


def _flown_guess(
    scenario: Scenario,
    dynamics: AscentDynamics,
    mesh: _Mesh,
    y0: np.ndarray,
    pitch_of_time: Callable[[float], float],
    last_duration_s: float,
):
    """States and thrust directions at the 2n+1 nodes and mid-points of every phase (at
    :meth:`_Mesh.fractions`), flown
    with the same dynamics and the environment's steering rule (yaw to the target plane or
    azimuth) at the pitch ``pitch_of_time(t)`` (rad): a guess that satisfies the dynamics,
    not necessarily the target. The last phase is flown for ``last_duration_s``."""
    if isinstance(scenario.target, HorizontalTarget):  # in the x-z plane, downrange +x

        def direction(t: float, y: np.ndarray) -> tuple:
            pitch = pitch_of_time(t)
            return math.cos(pitch), 0.0, math.sin(pitch)

    else:
        steering_rule = Flight(scenario)

        def direction(t: float, y: np.ndarray) -> tuple:
            attitude = Flight.attitude(Steering(pitch_of_time(t)), False, SCALAR)
            return steering_rule.thrust_direction(y, attitude, SCALAR)

    y = y0.copy()
    out = []
    fractions = mesh.fractions(scenario, y0, last_duration_s)
    for index, (phase, where) in enumerate(zip(mesh.phases, fractions, strict=True)):
        params = burning_params(scenario.vehicle, phase.burning)

        def f(t: float, state: np.ndarray, params=params) -> np.ndarray:
            return dynamics.derivatives(t, state, direction(t, state), params, SCALAR)

        y = y.copy()
        y[6] -= phase.mass_drop_kg
        last = index == len(mesh.phases) - 1
        duration = last_duration_s if last else phase.duration_s
        times = phase.start_s + where * duration
        states, directions = [], []
        for k, t in enumerate(times):
            states.append(y.copy())
            directions.append(direction(t, y))
            if k < len(times) - 1:
                y = rk4_step(f, t, y, times[k + 1] - t)
        out.append((np.array(states), np.array(directions)))
    return out


def linear_pitch_programme(start_s: float, end_s: float) -> Callable[[float], float]:
    """Pitch falling linearly from vertical at ``start_s`` to horizontal at ``end_s``."""
    return lambda t: 0.5 * math.pi * (1.0 - min(max((t - start_s) / (end_s - start_s), 0.0), 1.0))


def _horizontal(t: float) -> float:
    """The guess's pitch for a start in orbit: along the local horizontal, rad."""
    return 0.0


def solve_direct(
    scenario: Scenario,
    intervals_per_phase: int = 20,
    max_iterations: int = 500,
    guess_pitch: Callable[[float], float] | None = None,
    free_coasts: bool = False,
) -> DirectSolution:
    """The optimal ascent to the target of ``scenario`` (module docstring).

    A coarse mesh (10 intervals per phase) is solved first from a flown guess, with
    ``guess_pitch(t)`` (rad above the horizontal; default a pitch falling linearly from
    vertical to horizontal over the flight, or horizontal for a start in orbit); its
    solution, resampled, starts the requested mesh (mesh refinement, as in Betts 2010,
    ch. 4.7). Under a finite dynamic-pressure limit the coarse mesh is solved without it (a
    flown guess far from the optimum breaks a binding limit so far that IPOPT reports the
    problem infeasible), and the limit joins on the requested mesh, or on the coarse one
    again if that is all that was asked and the limit binds. ``free_coasts`` optimises the
    coasts between stages.

    Raises :class:`~.errors.NotConvergedError` with IPOPT's status and constraint violation
    when it does not converge.
    """
    started = time.perf_counter()
    clock = _Clock()
    start_s, y0 = optimisation_start(scenario)
    timeline = timeline_phases(scenario.vehicle, start_s)
    coarse = _Mesh.of(scenario, timeline, min(_COARSE_INTERVALS, intervals_per_phase))
    fine = _Mesh.of(scenario, timeline, intervals_per_phase)
    last = timeline[-1]
    last_guess = _LAST_PHASE_GUESS * last.duration_s
    if isinstance(scenario.target, HorizontalTarget):
        last_guess = horizontal_time_guess_s(scenario) - (last.start_s - start_s)
    if guess_pitch is None and starts_in_orbit(scenario):
        guess_pitch = _horizontal  # in orbit already: no climb to pitch over from
    elif guess_pitch is None:
        guess_pitch = linear_pitch_programme(start_s, last.start_s + last_guess)
    limited = math.isfinite(scenario.max_dynamic_pressure_pa)
    first = replace(scenario, max_dynamic_pressure_pa=math.inf) if limited else scenario
    dynamics = AscentDynamics.for_scenario(scenario)
    guess = _flown_guess(first, dynamics, coarse, y0, guess_pitch, last_guess)
    try:
        solution = _collocate(
            first,
            coarse,
            y0,
            guess,
            last_guess,
            max_iterations,
            clock,
            free_coasts,
            barrier="adaptive",
        )
    except NotConvergedError:
        solution = _collocate(
            first, coarse, y0, guess, last_guess, max_iterations, clock, free_coasts
        )
    if fine.counts != coarse.counts or (
        limited and peak_dynamic_pressure_pa(scenario, solution) > scenario.max_dynamic_pressure_pa
    ):
        solution = _refined(
            scenario, coarse, fine, y0, solution, max_iterations, clock, free_coasts
        )
    return replace(solution, solve_time_s=time.perf_counter() - started)


def _refined(
    scenario: Scenario,
    coarse: _Mesh,
    fine: _Mesh,
    y0: np.ndarray,
    solution: DirectSolution,
    max_iterations: int,
    clock: _Clock,
    free_coasts: bool,
) -> DirectSolution:
    """The NLP on the ``fine`` mesh, started from a solution on the ``coarse`` one."""
    starts = np.flatnonzero(np.diff(solution.times_s) == 0.0)
    last_start = solution.times_s[starts[-1]] if starts.size else solution.times_s[0]
    last_guess = solution.final_time_s - float(last_start)
    guess = _resampled(solution, coarse, fine.fractions(scenario, y0, last_guess))
    return _collocate(
        scenario,
        fine,
        y0,
        guess,
        last_guess,
        max_iterations,
        clock,
        free_coasts,
        solution.coasts_s,
        barrier="warm",
    )


def peak_dynamic_pressure_pa(scenario: Scenario, solution: DirectSolution) -> float:
    """Highest dynamic pressure at the solution's nodes and mid-points, Pa."""
    history, _ = flight_history_and_budget(
        scenario, solution.times_s, solution.states, solution.directions
    )
    return history.peak_dynamic_pressure_pa


def solve_direct_from_state(
    scenario: Scenario,
    y0: np.ndarray,
    phases: list,
    intervals_per_phase: int,
    guess_pitch: Callable[[float], float],
    last_duration_guess_s: float | None = None,
    max_iterations: int = 500,
    pitch_bounds: PitchBounds | None = None,
) -> DirectSolution:
    """Optimal ascent from the state ``y0`` (SI) at ``phases[0].start_s`` over ``phases``
    (the rest of a timeline, as from
    :func:`~ascentgym.baselines.optimal.phases.timeline_phases`), on one mesh of
    ``intervals_per_phase``, started from the guess flown from ``y0`` at the pitch
    ``guess_pitch(t)`` (rad) with the last phase lasting ``last_duration_guess_s`` (default
    95 % of its longest), with the pitch inside ``pitch_bounds`` when given. ``y0`` is
    the state at the start: the first phase may drop no mass. Raises
    :class:`~ascentgym.baselines.optimal.indirect.NotConvergedError` like
    :func:`solve_direct`."""
    started = time.perf_counter()
    if phases[0].mass_drop_kg != 0.0:
        raise ValueError(
            f"the first phase drops {phases[0].mass_drop_kg} kg at {phases[0].start_s} s; "
            "y0 must be the state after it (give the phase no mass drop)"
        )
    last = phases[-1]
    if last_duration_guess_s is None:
        last_duration_guess_s = _LAST_PHASE_GUESS * last.duration_s
    last_duration_guess_s = min(max(last_duration_guess_s, 1.0), last.duration_s)
    mesh = _Mesh.of(scenario, phases, intervals_per_phase)
    # The guess's last piece: the part of the last phase's guessed duration after its kinks.
    last_piece = last_duration_guess_s - (mesh.phases[-1].start_s - last.start_s)
    dynamics = AscentDynamics.for_scenario(scenario)
    guess = _flown_guess(scenario, dynamics, mesh, y0, guess_pitch, max(last_piece, 1.0))
    solution = _collocate(
        scenario,
        mesh,
        y0,
        guess,
        max(last_piece, 1.0),
        max_iterations,
        _Clock(),
        pitch_bounds=pitch_bounds,
    )
    return replace(solution, solve_time_s=time.perf_counter() - started)


def _resampled(solution: DirectSolution, coarse: _Mesh, fractions: list[np.ndarray]) -> list:
    """A solution on the ``coarse`` mesh, interpolated onto the fine one's nodes and
    mid-points at ``fractions`` of each phase (the same pieces)."""
    out = []
    offset = 0
    for n_coarse, where in zip(coarse.counts, fractions, strict=True):
        rows = slice(offset, offset + 2 * n_coarse + 1)
        offset += 2 * n_coarse + 1
        t_c = solution.times_s[rows]
        times = t_c[0] + where * (t_c[-1] - t_c[0])
        states = np.column_stack(
            [np.interp(times, t_c, solution.states[rows, k]) for k in range(7)]
        )
        directions = np.column_stack(
            [np.interp(times, t_c, solution.directions[rows, k]) for k in range(3)]
        )
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        out.append((states, directions))
    return out


def _scales(scenario: Scenario) -> tuple[float, float]:
    """Length (m) and speed (m/s) scales of the NLP: the body's radius and circular speed,
    or over a flat body the target's altitude and horizontal speed."""
    target = scenario.target
    if isinstance(target, HorizontalTarget):
        return target.altitude_m, target.horizontal_speed_mps
    radius = scenario.body.reference_radius_m
    return radius, math.sqrt(scenario.mu / radius)


def _wind_axis(symbolic: AscentDynamics, params) -> ca.Function:
    """Unit air-relative velocity of a state (7,): the attitude of a coasting vehicle.

    Unpowered, the direction is the body axis for the lift only; the lift model (C_L,alpha
    sin alpha, no induced drag) holds at small angles of attack, and left free the optimiser
    flies coasts at alpha = 90 deg for free normal force. A coast flies at zero angle of
    attack instead (in vacuum the attitude changes nothing)."""
    x = ca.SX.sym("x", 7)
    h = symbolic.body.altitude(x[0], x[1], x[2], CASADI)
    air = symbolic.air_velocity(x[0], x[1], x[2], h, params, CASADI)
    wind = ca.vertcat(x[3] - air[0], x[4] - air[1], x[5] - air[2])
    return ca.Function("wind_axis", [x], [wind / ca.norm_2(wind)])


def _dynamic_pressure_ratio(symbolic: AscentDynamics, params, scenario: Scenario) -> ca.Function:
    """Dynamic pressure of a state (7,) over the mission's limit (the env ends an episode
    above it). The heat-flux index is left out (as rho v^3 it is badly scaled far from the
    optimum); the packaged missions set its limit above their optimum's peak."""
    x = ca.SX.sym("x", 7)
    q, _heat = symbolic.dynamic_pressure(x, params, CASADI)
    return ca.Function("q_ratio", [x], [q / scenario.max_dynamic_pressure_pa])


def _pitch_from_reference(symbolic: AscentDynamics, params, bounds: PitchBounds) -> ca.Function:
    """The thrust's pitch above its :class:`PitchBounds` reference (rad) of a state (7,)
    and a unit thrust direction (3,)."""
    x, u = ca.SX.sym("x", 7), ca.SX.sym("u", 3)
    up = ca.vertcat(*symbolic.body.up(x[0], x[1], x[2], CASADI))
    vertical = ca.dot(u, up)
    # atan2 of the vertical and horizontal parts: asin(u . up) has no derivative where
    # the unit-norm constraint is not yet met and |u . up| > 1 (a NaN Jacobian).
    pitch = ca.atan2(vertical, CASADI.sqrt(ca.dot(u, u) - vertical**2))
    if bounds.relative_to_air:
        pitch = pitch - symbolic.air_flight_path_angle(*(x[k] for k in range(6)), params, CASADI)
    return ca.Function("pitch_from_reference", [x, u], [pitch])


def _collocate(
    scenario: Scenario,
    mesh: _Mesh,
    y0: np.ndarray,
    guess: list,
    last_duration_guess: float,
    max_iterations: int,
    clock: _Clock,
    free_coasts: bool = False,
    coasts_guess_s: tuple[float, ...] = (),
    barrier: str = "monotone",
    pitch_bounds: PitchBounds | None = None,
) -> DirectSolution:
    """One Hermite-Simpson NLP on ``mesh``, started from ``guess``: a flown one, or
    a solution on a coarser mesh, with its coasts ``coasts_guess_s``; ``barrier`` names the
    IPOPT barrier strategy of :data:`_BARRIER`; ``clock`` collects the build and IPOPT
    times; ``pitch_bounds`` holds the pitch at every burning node and mid-point."""
    built = time.perf_counter()
    vehicle = scenario.vehicle
    phases, counts = mesh.phases, mesh.counts
    fractions = mesh.fractions(scenario, y0, last_duration_guess)
    symbolic = AscentDynamics.for_scenario(symbolic_scenario(scenario))
    length, speed = _scales(scenario)
    m0 = vehicle.liftoff_mass_kg
    scale = np.array([length] * 3 + [speed] * 3 + [m0])
    time_scale = length / speed
    horizontal = isinstance(scenario.target, HorizontalTarget)

    x_sym, u_sym, t_sym = ca.SX.sym("x", 7), ca.SX.sym("u", 3), ca.SX.sym("t")
    altitude_km = ca.Function(
        "altitude_km", [x_sym], [symbolic.body.altitude(x_sym[0], x_sym[1], x_sym[2], CASADI) / 1e3]
    )
    # Above the surface, or above the start where it is lower (a state given below the
    # body's reference surface, e.g. a site on a larger ellipsoid).
    floor_km = min(0.0, float(scenario.body.altitude(*y0[:3].tolist(), SCALAR)) / 1e3)
    q_ratio = _dynamic_pressure_ratio(symbolic, burning_params(vehicle, ()), scenario)
    limited = math.isfinite(scenario.max_dynamic_pressure_pa)
    opti = ca.Opti()
    last_duration = opti.variable()
    target = terminal_target(scenario)
    coast_indices = mesh.coasts()
    if free_coasts:
        for i in coast_indices:
            check_free_coast(vehicle, phases[i])
    coast_vars = {i: opti.variable() for i in coast_indices} if free_coasts else {}

    node_states, node_dirs, node_times = [], [], []
    previous_end = None
    for index, (phase, n) in enumerate(zip(phases, counts, strict=True)):
        last = index == len(phases) - 1
        params = burning_params(vehicle, phase.burning)
        rhs = ca.Function(
            f"f{index}",
            [t_sym, x_sym, u_sym],
            [
                symbolic.derivatives(t_sym, x_sym, (u_sym[0], u_sym[1], u_sym[2]), params, CASADI)
                / scale
                * time_scale
            ],
        )
        duration = last_duration if last else coast_vars.get(index, phase.duration_s)
        where = fractions[index]
        xs = opti.variable(7, n + 1)  # scaled states at the nodes
        xm = opti.variable(7, n)  # ... and at the interval mid-points
        us = opti.variable(3, n + 1)
        um = opti.variable(3, n)
        if phase.burning:
            opti.subject_to(ca.sum1(us**2) == 1)
            opti.subject_to(ca.sum1(um**2) == 1)
            if pitch_bounds is not None:
                pitch = _pitch_from_reference(symbolic, params, pitch_bounds)
                for xk, uk in [(xs[:, k], us[:, k]) for k in range(n + 1)] + [
                    (xm[:, k], um[:, k]) for k in range(n)
                ]:
                    opti.subject_to(
                        opti.bounded(
                            pitch_bounds.low_rad, pitch(xk * scale, uk), pitch_bounds.high_rad
                        )
                    )
        else:  # coasting: the body axis along the relative wind (_wind_axis)
            axis = _wind_axis(symbolic, params)
            for k in range(n + 1):
                opti.subject_to(us[:, k] == axis(xs[:, k] * scale))
            for k in range(n):
                opti.subject_to(um[:, k] == axis(xm[:, k] * scale))
        for k in range(n):  # above the ground (km, on the body's own altitude), and
            # under the mission's dynamic-pressure limit
            opti.subject_to(altitude_km(xs[:, k + 1] * scale) >= floor_km)
            opti.subject_to(altitude_km(xm[:, k] * scale) >= floor_km)
            if limited:
                opti.subject_to(q_ratio(xs[:, k + 1] * scale) <= 1.0)
                opti.subject_to(q_ratio(xm[:, k] * scale) <= 1.0)
        for k in range(n):
            # The dynamics' time base is the timeline's (a free coast moves nothing in it:
            # thrust tables run from ignition, and nothing depends on time while coasting).
            t_k = phase.start_s + where[2 * k] * duration
            t_mid = phase.start_s + where[2 * k + 1] * duration
            t_1 = phase.start_s + where[2 * k + 2] * duration
            h = (where[2 * k + 2] - where[2 * k]) * duration / time_scale  # scaled step
            f_k = rhs(t_k, xs[:, k] * scale, us[:, k])
            f_1 = rhs(t_1, xs[:, k + 1] * scale, us[:, k + 1])
            f_m = rhs(t_mid, xm[:, k] * scale, um[:, k])
            opti.subject_to(xm[:, k] == 0.5 * (xs[:, k] + xs[:, k + 1]) + h / 8 * (f_k - f_1))
            opti.subject_to(xs[:, k + 1] == xs[:, k] + h / 6 * (f_k + 4 * f_m + f_1))
        drop = np.zeros(7)
        drop[6] = phase.mass_drop_kg / m0
        if previous_end is None:
            opti.subject_to(xs[:, 0] == y0 / scale)
        else:
            opti.subject_to(xs[:, 0] == previous_end - drop)
        previous_end = xs[:, n]
        guess_states, guess_dirs = guess[index]
        opti.set_initial(xs, (guess_states[0::2] / scale).T)
        opti.set_initial(xm, (guess_states[1::2] / scale).T)
        opti.set_initial(us, guess_dirs[0::2].T)
        opti.set_initial(um, guess_dirs[1::2].T)
        node_states.append((xs, xm))
        node_dirs.append((us, um))
        node_times.append((phase, duration))
    final = previous_end * scale
    conditions = target.conditions(
        [final[0], final[1], final[2]], [final[3], final[4], final[5]], ca.sqrt
    )
    opti.subject_to(ca.vertcat(*conditions) == 0)
    last_phase = phases[-1]
    opti.subject_to(
        opti.bounded(1e-6 * last_phase.duration_s, last_duration, last_phase.duration_s)
    )
    opti.set_initial(last_duration, last_duration_guess)
    for k, (i, variable) in enumerate(coast_vars.items()):
        opti.subject_to(variable >= 0.0)
        start = coasts_guess_s[k] if coasts_guess_s else phases[i].duration_s
        opti.set_initial(variable, start)
    # Minimum time to a horizontal burnout (the flat-body benchmarks); else maximum mass.
    opti.minimize(last_duration / time_scale if horizontal else -previous_end[6])
    opti.solver(
        "ipopt",
        {"print_time": False},
        {
            "max_iter": max_iterations,
            "print_level": 0,
            "sb": "yes",
            "tol": 1e-10,
            **_BARRIER[barrier],
        },
    )
    started = time.perf_counter()
    clock.build_s += started - built
    try:
        solution = opti.solve()
    except RuntimeError as error:
        clock.nlp_s += time.perf_counter() - started
        stats = opti.stats()
        violation = _violation(opti, opti.debug.value)
        raise NotConvergedError(
            f"IPOPT stopped: {stats.get('return_status', error)}",
            np.array([violation]),
            np.asarray(opti.debug.value(opti.x)).ravel(),
            int(stats.get("iter_count", -1)),
            progress=f"direct collocation, {sum(counts)} intervals: IPOPT failed",
        ) from error
    clock.nlp_s += time.perf_counter() - started
    times, states, directions = [], [], []
    shift = 0.0  # of the flight's clock against the timeline, by the free coasts
    for (phase, duration), (xs, xm), (us, um), where in zip(
        node_times, node_states, node_dirs, fractions, strict=True
    ):
        d = float(solution.value(duration)) if not isinstance(duration, float) else duration
        times.append(phase.start_s + shift + where * d)
        if not isinstance(duration, float) and phase is not last_phase:
            shift += d - phase.duration_s
        states.append(_interleave(solution.value(xs).T, solution.value(xm).T) * scale)
        directions.append(_interleave(solution.value(us).T, solution.value(um).T))
    stats = solution.stats()
    coasts = tuple(
        float(solution.value(coast_vars[i])) if i in coast_vars else phases[i].duration_s
        for i in coast_indices
    )
    return DirectSolution(
        final_time_s=float(times[-1][-1]),
        times_s=np.concatenate(times),
        states=np.concatenate(states),
        directions=np.concatenate(directions),
        solve_time_s=clock.build_s + clock.nlp_s,
        iterations=int(stats["iter_count"]),
        constraint_violation=_violation(opti, solution.value),
        build_time_s=clock.build_s,
        nlp_time_s=clock.nlp_s,
        coasts_s=coasts,
    )
