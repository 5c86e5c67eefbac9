"""Rewards and end-of-flight figures of the ascent environments (one flight or a batch).

Each function takes the step's ``orbit`` (from :func:`~ascentgym.envs.spaces.orbit_summary`),
so the osculating orbit is computed once per step for observation, reward and info.
"""

from __future__ import annotations

from typing import Any

from .config import RewardSpec
from .physics.flight import Flight


def orbit_errors(flight: Flight, orbit: dict[str, Any]) -> dict[str, Any]:
    """Injection figures and their errors to the target (SI, radians)."""
    s = flight.scenario
    return {
        "perigee_altitude_m": orbit["perigee_altitude_m"],
        "apogee_altitude_m": orbit["apogee_altitude_m"],
        "inclination_rad": orbit["inclination_rad"],
        "perigee_error_m": orbit["perigee_altitude_m"] - s.target_perigee_altitude_m,
        "apogee_error_m": orbit["apogee_altitude_m"] - s.target_apogee_altitude_m,
        "inclination_error_rad": orbit["inclination_rad"] - s.target_inclination_rad,
    }


def error_ratios(
    flight: Flight, errors: dict[str, Any], tolerance_scale: float = 1.0
) -> tuple[Any, Any, Any]:
    """Perigee, apogee and inclination errors over the mission file's tolerances times
    ``tolerance_scale`` (a training curriculum sets it > 1); 1 is on the tolerance."""
    s, ops = flight.scenario, flight.ops
    return (
        ops.fabs(errors["perigee_error_m"]) / (tolerance_scale * s.perigee_tolerance_m),
        ops.fabs(errors["apogee_error_m"]) / (tolerance_scale * s.apogee_tolerance_m),
        ops.fabs(errors["inclination_error_rad"]) / (tolerance_scale * s.inclination_tolerance_rad),
    )


def within_tolerance(flight: Flight, errors: dict[str, Any], tolerance_scale: float = 1.0) -> Any:
    """True where the orbit is inside the mission file's tolerances (times
    ``tolerance_scale``) and the flight has not crashed."""
    ops = flight.ops
    perigee, apogee, inclination = error_ratios(flight, errors, tolerance_scale)
    ok = ops.logical_and(ops.logical_and(perigee <= 1.0, apogee <= 1.0), inclination <= 1.0)
    return ops.logical_and(ok, ops.logical_not(flight.crashed))


def mass_fraction_kept(flight: Flight) -> Any:
    """(m - m_dry,final) / propellant of the last stage: 1 = nothing burned in it, 0 = all."""
    vehicle = flight.scenario.vehicle
    return (flight.y[..., 6] - vehicle.final_dry_mass_kg()) / vehicle.last_stage.propellant_kg


def terminal_reward(
    flight: Flight,
    spec: RewardSpec,
    failed: Any,
    errors: dict[str, Any],
    tolerance_scale: float = 1.0,
    burned_out: Any = False,
) -> Any:
    """End-of-episode reward (see :class:`~ascentgym.envs.config.RewardSpec`); the orbit
    tolerances are widened by ``tolerance_scale`` (a training curriculum sets it > 1);
    ``burned_out``: the last stage burned out short of the target energy."""
    ops = flight.ops
    cap = spec.orbit_error_cap
    band = spec.orbit_error_deadband / tolerance_scale
    terms = tuple(
        ops.maximum(ops.minimum(r, cap) - band, 0.0)
        for r in error_ratios(flight, errors, tolerance_scale)
    )
    gate = tolerance_scale / max(tolerance_scale, spec.mass_credit_scale)
    ratio = gate * (terms[0] + terms[1] + terms[2]) / 3.0
    if spec.orbit_error_scale == "log":
        terms = tuple(ops.log(1.0 + term) for term in terms)
    error = (terms[0] + terms[1] + terms[2]) / 3.0
    mass = ops.clip(mass_fraction_kept(flight), 0.0, 1.0)
    if spec.mass_credit == "near_orbit":
        mass = mass * ops.exp(-ratio)
    return (
        spec.final_mass_weight * mass
        - spec.orbit_error_weight * error
        - spec.crash_penalty * ops.where(failed, 1.0, 0.0)
        - spec.burnout_penalty * ops.where(burned_out, 1.0, 0.0)
    )


def shaping_potential(flight: Flight, orbit: dict[str, Any]) -> Any:
    """Phi = -(relative specific-energy deficit to the target), clipped to [-1, 0]."""
    target = flight.scenario.target_energy
    deficit = (target - orbit["energy"]) / abs(target)
    return -flight.ops.clip(deficit, 0.0, 1.0)
