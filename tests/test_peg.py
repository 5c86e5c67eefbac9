"""Powered Explicit Guidance (baselines/guidance/peg*.py).

* The thrust integrals and the time to go against quadrature and the rocket equation.
* Flat Moon, vacuum: the dymos "SSTO lunar ascent" (after Longuski, Guzmán & Prussing,
  *Optimal Control with Aerospace Applications*, 2014, ch. 4), whose minimum-time steering is
  the linear-tangent law tan(theta) = a t + b with a = -0.00828051 1/s, b = 2.74739928 and
  t_f = 481.7 s (481.716794 s by an independent shooting solution,
  ../shared/references/optimal-control-benchmarks.md). PEG, cycled every second from the
  pad, must reach the target within its own convergence and fly the optimum's steering.
* The default vehicle and mission, in vacuum and in the air, nominal and dispersed: inside
  the mission's tolerances (5 km, 0.1 deg), the time to go converging every cycle away
  from staging and cutoff.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from ascentgym.agents.evaluate import Reference, make_env
from ascentgym.agents.laws import guidance_laws
from ascentgym.baselines.guidance.peg import PoweredExplicitGuidance, peg_target
from ascentgym.baselines.guidance.peg_cycle import converge, first_guess, peg_cycle
from ascentgym.baselines.guidance.peg_integrals import (
    BurnArc,
    burn_arcs,
    steered_thrust,
    thrust_integrals,
    time_to_go,
)
from ascentgym.baselines.guidance.peg_tuning import tuned_peg
from ascentgym.baselines.guidance.policy import fly
from ascentgym.baselines.optimal.indirect import solve_horizontal_minimum_time
from ascentgym.baselines.optimal.phases import burning_params
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics.backend import SCALAR
from ascentgym.envs.physics.dynamics import AscentDynamics
from ascentgym.envs.physics.integrators import STEPPERS
from ascentgym.envs.physics.scenario import build_scenario
from ascentgym.experiments import EXPERIMENTS_DIR
from scipy.integrate import quad

#: PEG's own convergence: successive times to go agree within this, s (the law's default).
TOLERANCE_S = PoweredExplicitGuidance().tolerance_s
TERMINAL_S = PoweredExplicitGuidance().terminal_s

# Two burns around a coast: a heavy arc (fraction burned b = 0.54, the closed form) and a
# light one (b = 0.07, the series), then the lunar stage's b = 0.0014 (tau = 333 000 s).
ARCS = [
    BurnArc(0.0, 100.0, 7800.0, 42.2, 2844.0),
    BurnArc(100.0, 30.0, 3500.0, 0.0, 0.0),
    BurnArc(130.0, 40.0, 3500.0, 6.5, 3089.0),
]
LUNAR_ARC = [BurnArc(0.0, 481.7, 50_000.0, 0.15, 1_615_440.0)]


def _quadrature(arcs, weight):
    """int a(t) weight(t) dt over the arcs, by adaptive quadrature."""
    total = 0.0
    for arc in arcs:
        if arc.thrusting:

            def integrand(t, arc=arc):
                a = arc.exhaust_velocity_mps / (arc.tau_s - (t - arc.start_s))
                return a * weight(t)

            end = arc.start_s + arc.duration_s
            total += quad(integrand, arc.start_s, end, epsabs=0.0, epsrel=1e-13)[0]
    return total


@pytest.mark.parametrize("arcs", [ARCS, LUNAR_ARC], ids=["two_burns_and_a_coast", "lunar"])
def test_thrust_integrals_are_the_moments_of_the_thrust_acceleration(arcs):
    tgo = arcs[-1].start_s + arcs[-1].duration_s
    integrals = thrust_integrals(arcs)
    assert integrals.tgo_s == tgo
    expected = {
        "L": _quadrature(arcs, lambda t: 1.0),
        "J": _quadrature(arcs, lambda t: t),
        "H": _quadrature(arcs, lambda t: t * t),
        "S": _quadrature(arcs, lambda t: tgo - t),
        "Q": _quadrature(arcs, lambda t: t * (tgo - t)),
    }
    for name, value in expected.items():
        assert getattr(integrals, name) == pytest.approx(value, rel=1e-11), name
    # L is the rocket equation's velocity over each burn.
    rocket = sum(
        a.exhaust_velocity_mps * math.log(a.mass_kg / (a.mass_kg - a.mass_flow_kg_s * a.duration_s))
        for a in arcs
    )
    assert integrals.L == pytest.approx(rocket, rel=1e-13)


def test_steered_thrust_along_a_fixed_direction_is_l_and_s():
    direction = np.array([0.6, 0.0, 0.8])
    velocity, distance = steered_thrust(ARCS, lambda t: np.tile(direction, (t.size, 1)))
    integrals = thrust_integrals(ARCS)
    np.testing.assert_allclose(velocity, integrals.L * direction, rtol=1e-12)
    np.testing.assert_allclose(distance, integrals.S * direction, rtol=1e-12)


def test_time_to_go_burns_out_every_stage_but_the_last_and_gains_the_velocity():
    vehicle = build_scenario(*_default_specs()).vehicle
    stage2 = vehicle.stages[1]
    mass = 10_000.0
    arcs = burn_arcs(vehicle, stage2.ignition_time_s, mass)
    # Stage 2, the fairing at 130 s, the coast before stage 3, stage 3.
    assert [round(a.start_s, 6) for a in arcs][:2] == [
        0.0,
        round(130.0 - stage2.ignition_time_s, 6),
    ]
    assert arcs[1].mass_kg == pytest.approx(
        arcs[0].mass_kg - arcs[0].mass_flow_kg_s * arcs[0].duration_s - 150.0
    )
    assert not arcs[2].thrusting and arcs[2].duration_s == pytest.approx(30.0)
    capability = sum(a.delta_v_mps() for a in arcs)
    flown, capable = time_to_go(arcs, capability - 500.0)
    assert capable and len(flown) == len(arcs)
    assert flown[:-1] == arcs[:-1]
    assert sum(a.delta_v_mps() for a in flown) == pytest.approx(capability - 500.0, rel=1e-12)
    flown, capable = time_to_go(arcs, capability + 1.0)
    assert not capable and flown == arcs


def _default_specs():
    spec = load_experiment(None)
    return spec.vehicle, spec.mission


# ---------------------------------------------------------------------- flat Moon, vacuum
@pytest.fixture(scope="module")
def lunar():
    """PEG flown on the lunar ascent: a cycle every second, the thrust along the law
    between cycles, the engine cut at the time to go. Returns the scenario, the final
    time and state, (time, pitch, position controlled) per second and the cycles'
    convergence."""
    spec = load_experiment(EXPERIMENTS_DIR / "benchmarks" / "lunar_ascent.toml")
    scenario = build_scenario(spec.vehicle, spec.mission)
    dynamics = AscentDynamics.for_scenario(scenario)
    params = burning_params(scenario.vehicle, [0])
    step = STEPPERS["rk4"]
    body, target = scenario.body, peg_target(scenario)
    t, y = 0.0, scenario.initial_state.copy()
    arcs = burn_arcs(scenario.vehicle, t, y[6])
    solution, start_cycles = converge(
        first_guess(body, target, arcs, t, y[:3], y[3:6]), body, target, arcs, TOLERANCE_S, 50
    )
    steering, converged = [], []
    while True:
        law = solution
        h = min(1.0, law.tgo_s - (t - law.time_s))
        direction = law.direction(t)
        steering.append((t, math.atan2(direction[2], direction[0]), law.lam_dot.any()))

        def f(time_s, state, law=law):
            return dynamics.derivatives(time_s, state, tuple(law.direction(time_s)), params, SCALAR)

        y = step(f, t, y, h)
        t += h
        if h < 1.0:
            break
        arcs = burn_arcs(scenario.vehicle, t, y[6])
        terminal = solution.tgo_s - 1.0 <= TERMINAL_S
        solution = peg_cycle(
            solution, body, target, arcs, t, y[:3], y[3:6], TOLERANCE_S, not terminal
        )
        converged.append((t, solution.converged, terminal))
    return scenario, t, y, start_cycles, steering, converged


def test_lunar_ascent_reaches_the_target(lunar):
    _, _, y, start_cycles, _, converged = lunar
    assert start_cycles < 50
    # Target: 185 km, 1627 m/s horizontal, no vertical speed (the mission file).
    assert y[2] == pytest.approx(185e3, abs=1.0)
    assert y[3] == pytest.approx(1627.0, abs=0.01)
    assert y[5] == pytest.approx(0.0, abs=0.01)
    assert y[1] == 0.0 and y[4] == 0.0
    # From rest the pre-launch cycling leaves the time to go a few cycles from its fixed
    # point; from 10 s on, every cycle converged but those of the velocity-only last seconds.
    assert all(ok for t, ok, terminal in converged if t >= 10.0 and not terminal)


def test_lunar_ascent_flies_the_optimal_linear_tangent_law(lunar):
    _, t_f, y, _, steering, _ = lunar
    optimum = solve_horizontal_minimum_time(lunar[0])
    # Minimum time: the published 481.7 s, 481.716794 s by shooting; PEG within 0.01 s.
    assert t_f == pytest.approx(481.716794, abs=0.01)
    assert y[6] == pytest.approx(optimum.final_mass_kg, abs=0.01)
    times = np.array([s[0] for s in steering if s[2]])
    pitch = np.array([s[1] for s in steering if s[2]])
    tangent = optimum.directions[:, 2] / optimum.directions[:, 0]
    optimal_pitch = np.arctan(np.interp(times, optimum.times_s, tangent))
    # One cycle a second tracks the moving fixed point (the optimum from each new state)
    # with a lag: the velocity to go is decremented by the sensed velocity, which leaves
    # the last cycle's bias of a 120-deg turn behind (measured: 0.213 deg at most).
    assert np.degrees(np.abs(pitch - optimal_pitch)).max() < 0.25
    a, b = np.polyfit(times, np.tan(pitch), 1)
    assert a == pytest.approx(-0.00828051, rel=5e-3)
    assert b == pytest.approx(2.74739928, rel=5e-3)


# ---------------------------------------------------------------------- the default vehicle
def _staging_times(flight):
    """The flight's own ignition, burnout and separation times (dispersed ones included), s."""
    kinds = ("ignition", "burnout", "separation")
    return [
        float(t)
        for event, t in zip(flight.time_events, flight.event_time, strict=True)
        if event.kind in kinds and math.isfinite(t)
    ]


def _check_peg_flight(env, seed, tolerance_m, converging=True):
    """Fly PEG: the orbit inside ``tolerance_m`` and the mission's 0.1 deg, PEG engaged at
    the first-stage separation; with ``converging``, its time to go converged every cycle
    but within 10 s of a staging event and in the velocity-only last seconds."""
    law = PoweredExplicitGuidance()
    info = fly(env, law, seed=seed).info
    assert info["is_success"], info
    assert abs(info["perigee_error_m"]) < tolerance_m
    assert abs(info["apogee_error_m"]) < tolerance_m
    assert abs(info["inclination_error_rad"]) < math.radians(0.1)
    flight = env.unwrapped.task.flight
    separation = flight.event_time[[e.kind for e in flight.time_events].index("separation")]
    assert law.calls[0].time_s == pytest.approx(math.ceil(separation))
    events = _staging_times(flight)
    for call in law.calls if converging else ():
        near_staging = min(abs(call.time_s - e) for e in events) <= 10.0
        if not near_staging and call.tgo_s > TERMINAL_S:
            assert call.converged, call
    return info


def test_default_vehicle_in_vacuum_reaches_the_orbit():
    env = make_env(load_experiment(None, ['mission.atmosphere.model="vacuum"']))
    _check_peg_flight(env, 0, tolerance_m=100.0)


def test_default_mission_nominal_inside_the_tolerances():
    env = make_env(load_experiment(None))
    info = _check_peg_flight(env, 0, tolerance_m=100.0)
    assert info["final_mass_kg"] > 465.0


@pytest.mark.parametrize("seed", [1_000_000, 1_000_001, 1_000_077])
def test_dispersed_flights_inside_the_tolerances(seed):
    # PEG knows the nominal stage data, the staging it has seen and the thrust it senses
    # (without the sensing, seed 1_000_077 missed its perigee by 7.0 km). Its burn times
    # are the nominal ones, so under a dispersed mass flow its time to go drifts by
    # 0.03-0.1 s a cycle, more than its tolerance: the cycles' convergence is not checked.
    env = make_env(load_experiment(None), dispersions=True)
    _check_peg_flight(env, seed, tolerance_m=100.0, converging=False)


def test_peg_is_a_law_of_the_harness():
    spec = load_experiment(None)
    scenario = build_scenario(spec.vehicle, spec.mission)
    laws = guidance_laws(spec, Reference(scenario, 479.0, 315.0, None), None)
    assert "peg" in laws


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("tolerance_s", 0.0, "tolerance_s"),
        ("engage_stage", 0, "engage_stage"),
        ("abort_after_cycles", -1, "abort_after_cycles"),
        ("abort_shortfall", -0.1, "abort_shortfall"),
    ],
)
def test_bad_settings_are_clear_errors(field, value, message):
    with pytest.raises(ValueError, match=message):
        PoweredExplicitGuidance(**{field: value})


@pytest.mark.parametrize("margin", [0.0, 1.2])
def test_an_envelope_margin_outside_0_1_is_refused_before_tuning(margin):
    with pytest.raises(ValueError, match="envelope_margin"):
        tuned_peg(None, envelope_margin=margin)


# ---------------------------------------------------------------------- abort to orbit
NO_IGNITION = (
    "faults.enabled=true",
    "faults.no_ignition_probability=1",
    "faults.thrust_loss_probability=0",
    "faults.late_separation_probability=0",
)


def test_peg_aborts_to_the_rescue_orbit_when_the_boosters_do_not_ignite():
    """Without its strap-ons the vehicle cannot reach 500 km (it needs 3.35 s more of stage
    3, docs/faults.md), but it can reach a 412 km circular orbit: PEG retargets it and the
    engine is cut at its energy; without a [rescue] PEG flies on to burnout, short."""
    rescue = "mission.rescue.circular_altitude_km=412.0"
    env = make_env(load_experiment(None, (*NO_IGNITION, rescue)))
    law = PoweredExplicitGuidance()
    info = fly(env, law, seed=0).info
    assert info["fault_kind"] == "no_ignition"
    assert law.aborted_s is not None and info["cut_off"]
    assert info["is_rescued"] and not info["is_success"]
    assert abs(info["perigee_altitude_m"] - 412e3) < 5e3
    assert abs(info["apogee_altitude_m"] - 412e3) < 5e3
    alone = PoweredExplicitGuidance()
    info = fly(make_env(load_experiment(None, NO_IGNITION)), alone, seed=0).info
    assert alone.aborted_s is None and not info["cut_off"] and not info["is_success"]


def test_peg_does_not_abort_a_flight_that_can_reach_the_target():
    env = make_env(load_experiment(None, ["mission.rescue.circular_altitude_km=412.0"]))
    law = PoweredExplicitGuidance()
    assert fly(env, law, seed=0).info["is_success"] and law.aborted_s is None
