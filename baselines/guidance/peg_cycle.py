"""One guidance cycle of Powered Explicit Guidance, the Shuttle's closed-loop ascent law.

The equations are those of the Unified Powered Flight Guidance standard-ascent mode (Brand,
Brown, Higgins, "Space Shuttle GN&C equation document No. 24: Unified Powered Flight
Guidance", 1973; McHenry, Brand, Long, Cockrell, Thibodeau, "Space Shuttle ascent guidance,
navigation, and control", J. Astronaut. Sci. 27(1), 1979; the explicit solution of Jaggers,
AIAA 77-1051, 1977; read in the open PEGAS project's account of the document, Noiredd/PEGAS
``docs/upfg.md``), block by block:

1. update: the velocity to be gained ``v_go`` loses the velocity the thrust (and drag)
   gave since the last cycle, the sensed ``dv = v - v_prev - g dt``; when the same arc
   burned through the whole cycle, its thrust acceleration is the measured one (the
   document's ``tau = v_e / a_T``, with the mean of ``a_T`` over the cycle), so a
   dispersed thrust is seen;
2. time to go: the rocket equation over the burn arcs (:mod:`.peg_integrals`);
3. thrust integrals ``L, J, H, S, Q``;
4. turning rate: the thrust follows the linear-tangent law
   ``i_F(t) = unit(lambda + lambda_dot (t - t_lambda))`` with ``lambda = unit(v_go)``,
   ``t_lambda = t + J / L`` and ``lambda_dot = (r_go - S lambda) / (Q - S J / L)`` from the
   range to be gained ``r_go = r_d - (r + v t_go + r_grav) + r_bias``; the biases
   ``v_bias = v_go - v_thrust`` and ``r_bias = r_go - r_thrust`` carry what the thrust
   actually gives under that law into the next cycle;
5. gravity: the coast over ``t_go`` from the document's equivalent initial state
   ``(r - r_thrust / 10 - v_thrust t_go / 30, v + 1.2 r_thrust / t_go - v_thrust / 10)``
   gives ``v_grav`` and ``r_grav``. The document uses its conic extrapolation; here the coast
   is integrated (RK4) in the body's own gravity, J2 included, or the uniform field of a
   flat body;
6. cutoff state: the predicted cutoff position is put in the target plane at the target
   radius, the velocity there at the target speed and flight-path angle, and
   ``v_go = v_d - v - v_grav + v_bias``.

Two departures from the document, both measured on the flat-Moon benchmark of
``experiments/benchmarks/lunar_ascent.toml``
(whose indirect optimum is the minimum-time linear-tangent
law, t_f = 481.717 s, pitch from 70 deg to -51 deg):

* the thrust's velocity ``v_thrust = int a i_F dt`` and range ``r_thrust = int a i_F (t_go -
  t) dt`` are integrated by quadrature of the law itself (:func:`.peg_integrals.steered_thrust`)
  where the document expands them to second order in the turning angle, which a turn of
  120 deg does not bear;
* the free downrange component of ``r_go`` is the one that leaves ``lambda_dot`` with no
  downrange component, the transversality condition of a free downrange (the optimal thrust
  direction of a flat field has a constant horizontal component: Bryson & Ho, *Applied
  Optimal Control*, 1975, sec. 2.7), where the document takes ``lambda . r_go = S``
  (``lambda_dot`` normal to ``lambda``).

Flown with a cycle every second, PEG reaches the lunar target in 486.4 s with the
document's two choices, 484.5 s with the quadrature alone, 487.0 s with the downrange rule
alone and 481.718 s with both, where its steering is the optimum's (tests/test_peg.py).

The cycle has converged when its time to go agrees with the last cycle's, less the time
flown, within a tolerance (s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from ascentgym.baselines.guidance.peg_integrals import (
    BurnArc,
    steered_thrust,
    thrust_integrals,
    time_to_go,
)
from ascentgym.envs.physics.backend import SCALAR

#: Coast integration: RK4 steps of at most this many seconds (at least four steps).
_COAST_STEP_S = 10.0


def _unit(vector: np.ndarray) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    return vector / norm if norm > 0.0 else vector


@dataclass(frozen=True)
class PegTarget:
    """The cutoff PEG flies to: ``radius_m`` from the body's centre (on a flat body the
    altitude), ``speed_mps``, ``flight_path_angle_rad`` above the local horizontal, and the
    plane through the centre with unit angular-momentum direction ``normal``. ``flat_up``
    is the fixed vertical of a flat body (``None`` for a round one)."""

    radius_m: float
    speed_mps: float
    flight_path_angle_rad: float
    normal: np.ndarray
    flat_up: np.ndarray | None = None

    def up(self, position_m: np.ndarray) -> np.ndarray:
        """Local vertical at a point of the target plane."""
        return self.flat_up if self.flat_up is not None else _unit(position_m)

    def downrange(self, position_m: np.ndarray) -> np.ndarray:
        """Horizontal in-plane direction of flight at ``position_m``: normal x up."""
        return _unit(np.cross(self.normal, self.up(position_m)))

    def cutoff_state(self, predicted_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The desired cutoff position and velocity (m, m/s) nearest the predicted cutoff
        position: in the plane, at the target radius (altitude), downrange free."""
        in_plane = predicted_m - float(predicted_m @ self.normal) * self.normal
        up = self.up(in_plane)
        if self.flat_up is None:
            position = self.radius_m * up
        else:
            position = in_plane + (self.radius_m - float(in_plane @ up)) * up
        gamma = self.flight_path_angle_rad
        velocity = self.speed_mps * (
            math.sin(gamma) * up + math.cos(gamma) * self.downrange(position)
        )
        return position, velocity


@dataclass(frozen=True)
class PegSolution:
    """What one cycle leaves for the next and for steering (SI, ECI): the state it used
    (``time_s``, ``position_m``, ``velocity_mps``), ``vgo``, the desired cutoff position
    ``rd``, the biases ``rbias``, ``rgrav``, ``tgo_s``, the steering law (``lam``,
    ``lam_dot`` in 1/s, ``t_lambda_s``), whether it ``converged`` and whether the vehicle
    is ``capable`` of the velocity to be gained; if not, ``shortfall_mps``: by how much the
    burns left (their ideal delta-v) fall short of it."""

    time_s: float
    position_m: np.ndarray
    velocity_mps: np.ndarray
    vgo: np.ndarray
    rd: np.ndarray
    rbias: np.ndarray
    rgrav: np.ndarray
    tgo_s: float
    lam: np.ndarray
    lam_dot: np.ndarray
    t_lambda_s: float
    converged: bool = False
    capable: bool = True
    shortfall_mps: float = 0.0

    def direction(self, t_s: float) -> np.ndarray:
        """Unit thrust direction of the linear-tangent law at time ``t_s`` (s)."""
        return _unit(self.lam + self.lam_dot * (t_s - self.t_lambda_s))


def gravity(body: Any, position_m: np.ndarray) -> np.ndarray:
    """The body's gravitational acceleration at ``position_m``, m/s^2."""
    return np.array(body.gravity(*position_m.tolist(), SCALAR))


def coast(
    body: Any, position_m: np.ndarray, velocity_mps: np.ndarray, duration_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity after coasting ``duration_s`` in the body's gravity (RK4)."""
    steps = max(4, math.ceil(abs(duration_s) / _COAST_STEP_S))
    h = duration_s / steps
    r, v = position_m.copy(), velocity_mps.copy()
    for _ in range(steps):
        a1 = gravity(body, r)
        a2 = gravity(body, r + 0.5 * h * v)
        a3 = gravity(body, r + 0.5 * h * v + 0.25 * h * h * a1)
        a4 = gravity(body, r + h * v + 0.5 * h * h * a2)
        r = r + h * v + h * h / 6.0 * (a1 + a2 + a3)
        v = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return r, v


def measured_arc(arc: BurnArc, mean_acceleration_mps2: float, dt_s: float) -> BurnArc:
    """``arc`` (the one burning now) with the thrust acceleration measured over the last
    ``dt_s``: ``a = v_e / (tau - t)`` averages ``v_e / (tau + dt / 2)`` over it, to second
    order, so ``tau = v_e / a_mean - dt / 2`` (the mass flow is kept)."""
    if mean_acceleration_mps2 <= 0.0:
        return arc
    tau = arc.exhaust_velocity_mps / mean_acceleration_mps2 - 0.5 * dt_s
    return replace(arc, mass_kg=tau * arc.mass_flow_kg_s)


def first_guess(
    body: Any,
    target: PegTarget,
    arcs: list[BurnArc],
    time_s: float,
    position_m: np.ndarray,
    velocity_mps: np.ndarray,
) -> PegSolution:
    """A start for the cycles: the cutoff where the present velocity and gravity would
    carry the vehicle over the burn the speed deficit needs."""
    g = gravity(body, position_m)
    _, vd = target.cutoff_state(position_m)
    arcs_flown, _ = time_to_go(arcs, float(np.linalg.norm(vd - velocity_mps)))
    tgo = thrust_integrals(arcs_flown).tgo_s
    rgrav = 0.5 * g * tgo * tgo
    rd, vd = target.cutoff_state(position_m + velocity_mps * tgo + rgrav)
    vgo = vd - velocity_mps - g * tgo
    zero = np.zeros(3)
    return PegSolution(
        time_s, position_m, velocity_mps, vgo, rd, zero, rgrav, tgo, _unit(vgo), zero, time_s
    )


def peg_cycle(
    previous: PegSolution,
    body: Any,
    target: PegTarget,
    arcs: list[BurnArc],
    time_s: float,
    position_m: np.ndarray,
    velocity_mps: np.ndarray,
    tolerance_s: float,
    position_control: bool = True,
    thrust_sensed: bool = False,
) -> PegSolution:
    """One cycle (blocks 1-6 of the module docstring) at the state ``(time_s,
    position_m, velocity_mps)``; ``arcs`` are the burn arcs from now. Without
    ``position_control`` (the last seconds, where ``lambda_dot`` grows without bound as
    ``t_go`` goes to zero) the thrust points along ``v_go``: only the velocity is steered.
    ``thrust_sensed``: the first arc burned through the whole cycle (no staging event)."""
    r, v = position_m, velocity_mps
    dt = time_s - previous.time_s
    mean_gravity = 0.5 * (gravity(body, previous.position_m) + gravity(body, r))
    sensed = v - previous.velocity_mps - mean_gravity * dt
    vgo = previous.vgo - sensed
    if thrust_sensed and dt > 0.0 and arcs and arcs[0].thrusting:
        arcs = [measured_arc(arcs[0], float(np.linalg.norm(sensed)) / dt, dt), *arcs[1:]]
    speed_to_go = float(np.linalg.norm(vgo))
    arcs_flown, capable = time_to_go(arcs, speed_to_go)
    shortfall = 0.0 if capable else speed_to_go - sum(a.delta_v_mps() for a in arcs)
    thrust = thrust_integrals(arcs_flown)
    tgo = thrust.tgo_s
    if tgo <= 0.0 or thrust.L <= 0.0:
        return replace(previous, time_s=time_s, position_m=r, velocity_mps=v, vgo=vgo, tgo_s=0.0)
    L, J, S, Q = thrust.L, thrust.J, thrust.S, thrust.Q
    lam = _unit(vgo)
    rgrav = previous.rgrav * (tgo / previous.tgo_s) ** 2 if previous.tgo_s > 0 else previous.rgrav
    rgo = previous.rd - (r + v * tgo + rgrav) + previous.rbias
    # Downrange is free: its component of r_go makes lambda_dot vertical and crossrange.
    downrange = target.downrange(previous.rd)
    rgo = rgo + (S * float(lam @ downrange) - float(rgo @ downrange)) * downrange
    k = J / L
    lam_dot = (rgo - S * lam) / (Q - S * k) if position_control else np.zeros(3)

    def law(times: np.ndarray) -> np.ndarray:
        directions = lam[None, :] + (times - k)[:, None] * lam_dot[None, :]
        return directions / np.linalg.norm(directions, axis=1)[:, None]

    v_thrust, r_thrust = steered_thrust(arcs_flown, law)
    vbias, rbias = vgo - v_thrust, rgo - r_thrust
    rc1 = r - 0.1 * r_thrust - v_thrust * tgo / 30.0
    vc1 = v + 1.2 * r_thrust / tgo - 0.1 * v_thrust
    rc2, vc2 = coast(body, rc1, vc1, tgo)
    vgrav, rgrav = vc2 - vc1, rc2 - rc1 - vc1 * tgo
    rd, vd = target.cutoff_state(r + v * tgo + rgrav + r_thrust)
    converged = abs(tgo - (previous.tgo_s - dt)) < tolerance_s
    return PegSolution(
        time_s,
        r,
        v,
        vd - v - vgrav + vbias,
        rd,
        rbias,
        rgrav,
        tgo,
        lam,
        lam_dot,
        time_s + k,
        converged,
        capable,
        shortfall,
    )


def converge(
    solution: PegSolution,
    body: Any,
    target: PegTarget,
    arcs: list[BurnArc],
    tolerance_s: float,
    max_cycles: int,
) -> tuple[PegSolution, int]:
    """Cycle at the solution's own state until it converges (the pre-thrust cycling);
    returns the last solution and the cycles run."""
    for cycle in range(1, max_cycles + 1):
        solution = peg_cycle(
            solution,
            body,
            target,
            arcs,
            solution.time_s,
            solution.position_m,
            solution.velocity_mps,
            tolerance_s,
        )
        if solution.converged:
            return solution, cycle
    return solution, max_cycles
