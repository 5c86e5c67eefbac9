"""Faults: the faulted timeline, the flight it gives, the seeded draws and the rescue.

References:
* Mass conservation of a burning group, dm/dt = -mdot with mdot = T_vac / (g0 Isp_vac)
  (Sutton & Biblarz, *Rocket Propulsion Elements*, 9th ed., eq. 2-14 and 3-30): a group
  that loses the fraction s of its thrust at tau_f with the same Isp burns the rest of its
  propellant at (1 - s) mdot, so it burns out at tau_f + (t_b - tau_f) / (1 - s); one that
  loses all keeps P - mdot tau_f of its propellant P.
* g0 = 9.80665 m/s^2 (standard gravity, 3rd CGPM 1901).
"""

from __future__ import annotations

import math
from dataclasses import replace

import ascentgym.envs.registration  # noqa: F401  (registers the envs)
import gymnasium as gym
import numpy as np
import pytest
from ascentgym.envs.config import FaultSpec, load_experiment
from ascentgym.envs.faults import draw_fault, rescue_reached
from ascentgym.envs.physics.backend import SCALAR
from ascentgym.envs.physics.flight import Flight, Steering
from ascentgym.envs.physics.scenario import build_scenario
from ascentgym.envs.physics.schema import ConfigError
from ascentgym.envs.physics.vehicle import Dispersion, Fault, build_vehicle
from ascentgym.envs.task import AscentTask
from ascentgym.envs.vector_env import AscentVectorEnv

G0 = 9.80665
#: The rescue the default mission leaves out (its file is the shipped policy's): docs/faults.md.
RESCUE = ("mission.rescue.circular_altitude_km=412.0",)
FAULTS = ("faults.enabled=true",)
#: Group indices of the default vehicle: three stages, then the strap-ons.
STAGE1, STAGE2, STAGE3, BOOSTERS = range(4)


@pytest.fixture(scope="module")
def spec():
    return load_experiment(None, list(RESCUE))


@pytest.fixture(scope="module")
def scenario(spec):
    return build_scenario(spec.vehicle, spec.mission)


# ---------------------------------------------------------------------------- timeline


def test_partial_loss_burns_the_rest_at_the_lower_flow(spec):
    stage2 = spec.vehicle.stages[1]  # no thrust table
    nominal = build_vehicle(spec.vehicle).groups[STAGE2]
    strike, lost = nominal.ignition_time_s + 40.0, 0.25
    faulted = build_vehicle(spec.vehicle, fault=Fault("thrust_loss", STAGE2, strike, lost))
    group = faulted.groups[STAGE2]
    mdot = stage2.thrust_vac_n / (G0 * stage2.isp_vac_s)
    burn = stage2.propellant_mass_kg / mdot
    assert nominal.burn_time_s == pytest.approx(burn, rel=1e-12)
    assert group.burn_time_s == pytest.approx(40.0 + (burn - 40.0) / (1.0 - lost), rel=1e-12)
    assert group.fault_time_s == strike and group.fault_thrust_scale == 1.0 - lost
    # Stage 3 ignites its coast after the later separation.
    delay = group.separation_time_s - nominal.separation_time_s
    assert delay == pytest.approx((burn - 40.0) * lost / (1.0 - lost), rel=1e-12)
    assert faulted.groups[STAGE3].ignition_time_s == pytest.approx(
        build_vehicle(spec.vehicle).groups[STAGE3].ignition_time_s + delay, rel=1e-12
    )
    assert faulted.liftoff_mass_kg == pytest.approx(build_vehicle(spec.vehicle).liftoff_mass_kg)


def test_total_loss_keeps_the_unburnt_propellant_until_separation(spec):
    stage1 = spec.vehicle.stages[0]
    faulted = build_vehicle(spec.vehicle, fault=Fault("thrust_loss", STAGE1, 30.0, 1.0))
    group = faulted.groups[STAGE1]
    mdot = stage1.thrust_vac_n / (G0 * stage1.isp_vac_s)
    assert group.burn_time_s == 30.0
    assert group.propellant_kg == pytest.approx(mdot * 30.0, rel=1e-12)
    assert group.dry_mass_kg == pytest.approx(
        stage1.dry_mass_kg + stage1.propellant_mass_kg - mdot * 30.0, rel=1e-12
    )
    # The first stage waits for its strap-ons (which burn on) before it goes.
    assert group.separation_time_s == faulted.groups[BOOSTERS].separation_time_s


def test_a_booster_group_that_does_not_ignite_burns_nothing(spec):
    faulted = build_vehicle(spec.vehicle, fault=Fault("no_ignition", BOOSTERS, 0.0, 1.0))
    group = faulted.groups[BOOSTERS]
    booster = spec.vehicle.boosters[0]
    assert group.burn_time_s == 0.0 and group.propellant_kg == 0.0
    assert group.dry_mass_kg == pytest.approx(
        booster.count * (booster.dry_mass_kg + booster.propellant_mass_kg)
    )


def test_a_late_separation_delays_every_later_ignition(spec):
    nominal = build_vehicle(spec.vehicle)
    late = Fault("late_separation", STAGE1, nominal.groups[0].separation_time_s, 4.0)
    faulted = build_vehicle(spec.vehicle, fault=late)
    for g in (STAGE1, STAGE2):
        late = faulted.groups[g].separation_time_s - nominal.groups[g].separation_time_s
        assert late == pytest.approx(4.0, rel=1e-9)
    assert faulted.groups[STAGE3].ignition_time_s == pytest.approx(
        nominal.groups[STAGE3].ignition_time_s + 4.0, rel=1e-12
    )


def test_a_stretched_booster_burn_holds_the_first_stage_until_the_boosters_go(spec):
    # A 93 % strap-on loss at 18 s stretches their burn to 396 s, past stage 1's burnout.
    # This draw (found flying training.faults) once made the first stage wait by
    # t + (t_b - t), one ulp short of the boosters' separation, and the timeline check
    # refused the vehicle it had built.
    thrust = (1.0085214226421269, 1.000339281824371, 1.0001374958361842, 0.9928542027896704)
    fault = Fault("thrust_loss", BOOSTERS, 18.237158521749954, 0.9323318650260302)
    faulted = build_vehicle(spec.vehicle, Dispersion(thrust=thrust), fault)
    boosters, stage1 = faulted.groups[BOOSTERS], faulted.groups[STAGE1]
    assert stage1.burnout_time_s < boosters.separation_time_s == stage1.separation_time_s
    assert faulted.groups[STAGE2].ignition_time_s == boosters.separation_time_s


def test_a_fault_outside_the_burn_is_refused(spec):
    with pytest.raises(ValueError, match="outside its burn"):
        build_vehicle(spec.vehicle, fault=Fault("thrust_loss", BOOSTERS, 100.0, 0.5))


# ---------------------------------------------------------------------------- flight


def _fly_vertical(scenario, vehicle, until_s):
    flight = Flight(scenario, faults=True)
    flight.start([vehicle])
    log = [(float(flight.t), float(flight.y[6]))]
    while flight.t < until_s - 1e-9 and not flight.crashed:
        flight.advance(1.0, Steering(0.5 * math.pi))
        log.append((float(flight.t), float(flight.y[6])))
    return flight, dict(log)


def test_a_total_booster_loss_changes_the_flight_as_the_physics_says(spec, scenario):
    """From the strike the mass falls at stage 1's flow alone, and the strap-ons go at once
    (no separation delay) with their unburnt propellant."""
    strike = 10.0
    fault = Fault("thrust_loss", BOOSTERS, strike, 1.0)
    nominal_flight, nominal = _fly_vertical(scenario, scenario.vehicle, 30.0)
    faulted_flight, faulted = _fly_vertical(
        scenario, scenario.vehicle_with(Dispersion(), fault), 30.0
    )
    for t in range(0, int(strike)):  # the same flight up to the strike
        assert faulted[float(t)] == nominal[float(t)]
    stage1 = spec.vehicle.stages[0]
    booster = spec.vehicle.boosters[0]
    mdot1 = stage1.thrust_vac_n / (G0 * stage1.isp_vac_s)
    booster_mdot = booster.count * booster.thrust_vac_n / (G0 * booster.isp_vac_s)
    table = booster.thrust_table
    burned = booster_mdot * np.trapezoid(
        np.interp(np.linspace(0, strike, 10001), table.time_s, table.fraction),
        np.linspace(0, strike, 10001),
    )
    dropped = booster.count * (booster.dry_mass_kg + booster.propellant_mass_kg) - burned
    assert faulted[strike] == pytest.approx(nominal[strike] - dropped, rel=1e-9)
    assert faulted[strike + 1.0] - faulted[strike] == pytest.approx(-mdot1, rel=1e-12)
    assert faulted[25.0] - faulted[24.0] == pytest.approx(-mdot1, rel=1e-12)
    # Fewer engines, lighter vehicle: the flight is lower and slower than the nominal one.
    assert np.linalg.norm(faulted_flight.y[3:6]) < np.linalg.norm(nominal_flight.y[3:6])


def test_a_partial_loss_scales_the_sensed_thrust(scenario):
    fault = Fault("thrust_loss", STAGE1, 60.0, 0.4)
    vehicle = scenario.vehicle_with(Dispersion(), fault)
    flight, _ = _fly_vertical(scenario, vehicle, 59.0)
    pressure = flight.dynamics.atmosphere_at(
        scenario.body.altitude(*flight.y[:3].tolist(), SCALAR), flight.params, SCALAR
    )[0]
    before, _ = flight.dynamics.thrust_and_flow(flight.t, pressure, flight.params, SCALAR)
    flight.advance(1.0, Steering(0.5 * math.pi))
    assert flight.t == 60.0
    after, flow = flight.dynamics.thrust_and_flow(flight.t, pressure, flight.params, SCALAR)
    stage1 = scenario.vehicle.groups[STAGE1]
    assert flow == pytest.approx(0.6 * stage1.mass_flow_kg_s, rel=1e-12)
    assert before - after == pytest.approx(0.4 * stage1.thrust_vac_n, rel=1e-12)


# ---------------------------------------------------------------------------- draws


def _final_info(overrides, seed, action=0.3):
    env = gym.make("ascentgym/Ascent-v0", overrides=list(overrides))
    env.reset(seed=seed)
    done, info = False, {}
    while not done:
        _, _, terminated, truncated, info = env.step(np.array([action], dtype=np.float32))
        done = terminated or truncated
    return info


def test_seeded_draws_are_reproducible_and_vary_with_the_seed(scenario):
    spec = FaultSpec(enabled=True)
    draws = [draw_fault(spec, scenario.vehicle, np.random.default_rng(s)) for s in range(40)]
    again = [draw_fault(spec, scenario.vehicle, np.random.default_rng(s)) for s in range(40)]
    assert draws == again
    kinds = {d.kind for d in draws if d is not None}
    assert kinds == {"thrust_loss", "no_ignition", "late_separation"}
    assert all(d is not None for d in draws)  # the probabilities sum to 1
    assert len({d.time_s for d in draws if d.kind == "thrust_loss"}) > 10


def test_a_draw_without_a_fault_flies_the_nominal_flight():
    none = (*FAULTS, "faults.thrust_loss_probability=0.0", "faults.no_ignition_probability=0.0",
            "faults.late_separation_probability=0.0")
    nominal, faulted = _final_info((), 7), _final_info(none, 7)
    assert faulted["fault_kind"] == "none" and math.isnan(faulted["fault_time_s"])
    for key in ("final_mass_kg", "perigee_altitude_m", "apogee_altitude_m", "time_s"):
        assert faulted[key] == nominal[key]


def test_the_final_info_names_the_fault_and_the_single_and_vector_env_agree():
    seeds = [11, 12, 13]
    singles = [_final_info(FAULTS, s) for s in seeds]
    venv = AscentVectorEnv(3, overrides=list(FAULTS), autoreset_mode="SameStep")
    venv.reset(seed=seeds)
    finals: dict[int, dict] = {}
    while len(finals) < 3:
        _, _, terminated, truncated, info = venv.step(np.full((3, 1), 0.3, dtype=np.float32))
        for k in np.flatnonzero(terminated | truncated):
            final = info["final_info"]
            finals.setdefault(int(k), {key: v[k] for key, v in final.items() if key[0] != "_"
                                       and not isinstance(v, dict)})
    for k, single in enumerate(singles):
        assert single["fault_kind"] in ("thrust_loss", "no_ignition", "late_separation")
        assert single["fault_group"] in ("stage1", "stage2", "stage3", "strap-ons")
        assert np.isfinite(single["fault_time_s"]) and single["fault_size"] > 0
        for key in ("final_mass_kg", "fault_time_s", "fault_size", "fault_kind_index"):
            assert finals[k][key] == pytest.approx(single[key], rel=1e-9)


def test_faults_combine_with_the_dispersions():
    both = _final_info((*FAULTS, "dispersions.enabled=true"), 5)
    faults_only = _final_info(FAULTS, 5)
    dispersed = _final_info(("dispersions.enabled=true",), 5)
    assert both["fault_kind"] == faults_only["fault_kind"]  # drawn after the dispersions
    assert both["final_mass_kg"] not in (faults_only["final_mass_kg"], dispersed["final_mass_kg"])


def test_the_compiled_batch_refuses_faults():
    spec = load_experiment(None, [*FAULTS, 'env.backend="jax"'])
    with pytest.raises(ValueError, match="does not fly faults"):
        AscentTask(spec, batch=4, backend="jax")


# ---------------------------------------------------------------------------- config


@pytest.mark.parametrize(
    ("override", "key", "reason"),
    [
        ("faults.thrust_loss_probability=0.9", "faults.late_separation_probability", "above 1"),
        ("faults.window_start_s=700.0", "faults.window_end_s", "after window_start_s"),
        ("faults.thrust_loss_min=0.8 faults.thrust_loss_max=0.5", "faults.thrust_loss_max",
         "at least thrust_loss_min"),
        ("faults.thrust_loss_max=1.5", "faults.thrust_loss_max", "at most 1.0"),
        ("faults.kind=1", "faults.kind", "unknown key"),
        ("mission.rescue.circular_altitude_km=412.0 mission.rescue.perigee_altitude_km=300.0",
         "mission.rescue.circular_altitude_km",
         "exactly one"),
        ("mission.rescue.circular_altitude_km=600.0", "rescue", "below the target"),
    ],
)
def test_bad_fault_and_rescue_values_name_the_key(override, key, reason):
    with pytest.raises(ConfigError) as error:
        load_experiment(None, override.split())
    assert key in str(error.value) and reason in str(error.value)


# ---------------------------------------------------------------------------- rescue


class _Judged:
    """What :func:`rescue_reached` reads of a flight."""

    ops = SCALAR
    crashed = False

    def __init__(self, scenario):
        self.scenario = scenario


@pytest.mark.parametrize(
    ("perigee_km", "apogee_km", "inclination_error_deg", "rescued"),
    [
        (412.0, 415.0, 0.0, True),
        (407.5, 416.0, 0.05, True),  # the perigee 4.5 km low, apogee 8.5 km above it
        (406.0, 410.0, 0.0, False),  # the perigee more than its 5 km tolerance low
        (420.0, 440.0, 0.0, False),  # not circular within 5 + 5 km
        (412.0, 415.0, 0.2, False),  # the plane lost (keep_inclination)
    ],
)
def test_the_rescue_orbit_is_judged_by_the_mission_tolerances(
    scenario, perigee_km, apogee_km, inclination_error_deg, rescued
):
    assert scenario.mission_spec.rescue.circular_altitude_km == 412.0
    errors = {
        "perigee_altitude_m": perigee_km * 1e3,
        "apogee_altitude_m": apogee_km * 1e3,
        "inclination_error_rad": math.radians(inclination_error_deg),
    }
    assert bool(rescue_reached(_Judged(scenario), errors)) is rescued


def test_a_perigee_rescue_takes_any_apogee(scenario):
    mission = replace(
        scenario.mission_spec,
        rescue=replace(scenario.mission_spec.rescue, circular_altitude_km=None,
                       perigee_altitude_km=300.0, keep_inclination=False),
    )
    judged = _Judged(replace(scenario, mission_spec=mission))
    errors = {"perigee_altitude_m": 296e3, "apogee_altitude_m": 900e3,
              "inclination_error_rad": math.radians(3.0)}
    assert rescue_reached(judged, errors)
    assert not rescue_reached(judged, {**errors, "perigee_altitude_m": 294e3})


def test_peg_predicts_a_faulted_flight_that_would_burn_its_whole_mass():
    """After a fault the mass can be less than PEG's nominal timeline burns: the rocket
    equation's limit (infinite delta-v at zero mass) keeps its time to go finite."""
    from ascentgym.baselines.guidance.peg_integrals import BurnArc, time_to_go

    arc = BurnArc(0.0, 200.0, 1000.0, 10.0, 3000.0)  # tau = 100 s < 200 s
    assert arc.delta_v_mps() == math.inf
    flown, capable = time_to_go([arc], 2000.0)
    assert capable
    assert flown[0].duration_s == pytest.approx(100.0 * (1.0 - math.exp(-2000.0 / 3000.0)))
