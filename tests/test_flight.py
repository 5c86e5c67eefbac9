"""Tests of :class:`ascentgym.envs.physics.flight.Flight` and the ascent right-hand side.

References:
* Tsiolkovsky: dv = g0 Isp ln(m0/mf) (Sutton & Biblarz, *Rocket Propulsion Elements*, 9th
  ed., ch. 4; Curtis, *Orbital Mechanics for Engineering Students*, 3rd ed., ch. 11),
  g0 = 9.80665 m/s^2 (CGPM 1901).
* Specific orbital energy v^2/2 - mu/r and the angular momentum r x v are constants of the
  two-body (Kepler) motion (Vallado, *Fundamentals of Astrodynamics and Applications*, 4th
  ed., ch. 1-2); mu = 3.986004418e14 m^3/s^2 (WGS-84, NIMA TR8350.2).
"""

from __future__ import annotations

import ast
import itertools
import math
import subprocess
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pytest
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics import flight as flight_module
from ascentgym.envs.physics.atmosphere import Vacuum
from ascentgym.envs.physics.backend import ARRAY, SCALAR
from ascentgym.envs.physics.dynamics import AscentDynamics, FlightParams
from ascentgym.envs.physics.earth import FlatBody
from ascentgym.envs.physics.flight import (
    BURNOUT,
    CUTOFF,
    FAIRING,
    IGNITION,
    JETTISON,
    RISE_END,
    SEPARATION,
    Flight,
    Steering,
)
from ascentgym.envs.physics.integrators import integrate_adaptive, rk4_step
from ascentgym.envs.physics.scenario import build_scenario
from ascentgym.envs.physics.specs import AeroSpec, FairingSpec, StageSpec, ThrustTable, VehicleSpec
from ascentgym.envs.physics.vehicle import Dispersion, build_vehicle

G0 = 9.80665  # standard gravity, m/s^2 (CGPM 1901)
WGS84_GM = 3.986004418e14  # m^3/s^2 (NIMA TR8350.2)
WGS84_A = 6378137.0  # m (NIMA TR8350.2)
PITCH = math.radians(20.0)
PHYSICS_DIR = Path(flight_module.__file__).resolve().parent


# ---------------------------------------------------------------------------- helpers


@dataclass
class Log:
    """What a :class:`Flight` did: time events (index, t, mass before, mass after) and
    state events (kind, t, state before, state after), recorded as they are applied."""

    time_events: list = field(default_factory=list)
    state_events: list = field(default_factory=list)


def _recorded(flight: Flight) -> Log:
    """Hook the flight's event application (scalar flights) to log when events happen."""
    log = Log()
    apply_time, apply_state = flight._apply_time_events, flight._apply_state_event

    def time_events():
        before, mass = list(flight.event_done), float(flight.y[6])
        apply_time()
        for e, (was, now) in enumerate(zip(before, flight.event_done, strict=True)):
            if now and not was:
                log.time_events.append((e, float(flight.t), mass, float(flight.y[6])))

    def state_event(kind, due):
        y = flight.y.copy()
        apply_state(kind, due)
        if due:
            log.state_events.append((kind, float(flight.t), y, flight.y.copy()))

    flight._apply_time_events = time_events
    flight._apply_state_event = state_event
    return log


def _fly(scenario, pitch=PITCH, vehicle=None, t_max=None, step=1.0, **kw):
    flight = Flight(scenario, **kw)
    log = _recorded(flight)
    flight.start([vehicle or scenario.vehicle])
    t_max = scenario.max_time_s if t_max is None else t_max
    while not (flight.cut_off or flight.crashed) and flight.t < t_max - 1e-9:
        flight.advance(step, Steering(pitch))
    return flight, log


def _altitude(scenario, y):
    return scenario.body.altitude(*y[:3].tolist(), SCALAR)


def _energy(y, mu=WGS84_GM):
    return 0.5 * float(y[3:6] @ y[3:6]) - mu / float(np.linalg.norm(y[:3]))


@pytest.fixture(scope="module")
def default_scenario():
    spec = load_experiment()
    return build_scenario(spec.vehicle, spec.mission)


@pytest.fixture(scope="module")
def default_flight(default_scenario):
    return _fly(default_scenario)


@pytest.fixture(scope="module")
def vacuum_scenario():
    spec = load_experiment(None, ["mission.atmosphere.model=vacuum", "mission.body.j2=false"])
    return build_scenario(spec.vehicle, spec.mission)


# ---------------------------------------------------------------------------- rocket equation


def _one_stage(table=None):
    stage = StageSpec(
        name="s1",
        dry_mass_kg=800.0,
        thrust_vac_n=150_000.0,
        isp_vac_s=310.0,
        propellant_mass_kg=9000.0,
        nozzle_exit_area_m2=0.5,  # no back-pressure loss in vacuum
        thrust_table=table,
    )
    spec = VehicleSpec(
        name="one", payload_mass_kg=200.0, aero=AeroSpec(reference_area_m2=1.0), stages=(stage,)
    )
    return build_vehicle(spec)


@pytest.mark.parametrize(
    "table",
    [None, ThrustTable(time_s=(0.0, 10.0, 40.0), fraction=(1.2, 0.7, 1.0))],
    ids=["constant", "table"],
)
def test_tsiolkovsky_with_adaptive_integrator(table):
    """Vacuum, zero gravity, thrust along a fixed axis: dv = g0 Isp ln(m0/mf) to 1e-9."""
    vehicle = _one_stage(table)
    group = vehicle.groups[0]
    dynamics = AscentDynamics(
        FlatBody(0.0),  # uniform gravity of zero: no gravity at all
        Vacuum(),
        None,
        [None if table is None else (np.array(table.time_s), np.array(table.fraction))],
        np.array([0.0]),
        np.array([0.0]),
        0.0,
    )
    params = FlightParams(
        active=[1.0],
        ignition_time_s=[0.0],
        thrust_vac_n=[150_000.0],
        mass_flow_kg_s=[150_000.0 / (G0 * 310.0)],
        nozzle_exit_area_m2=[0.5],
        reference_area_m2=1.0,
        drag_scale=1.0,
        density_scale=1.0,
    )
    direction = (0.6, 0.0, 0.8)

    def f(t, y):
        return dynamics.derivatives(t, y, direction, params, SCALAR)

    m0 = 200.0 + 800.0 + 9000.0
    y = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, m0])
    # Integrate piecewise between the table's breakpoints (the flow has kinks there).
    knots = [0.0] + [k for k in (table.time_s[1:] if table else ()) if k < group.burn_time_s]
    knots.append(group.burn_time_s)
    for t0, t1 in itertools.pairwise(knots):
        y = integrate_adaptive(f, t0, y, t1, rtol=1e-12, atol=1e-12).y[:, -1]
    mf = y[6]
    assert mf == pytest.approx(1000.0, rel=1e-9)  # all the propellant, and only it, is spent
    expected = G0 * 310.0 * math.log(m0 / mf)
    speed = float(np.linalg.norm(y[3:6]))
    assert speed == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(y[3:6] / speed, direction, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- time events


def test_time_events_happen_at_the_timeline_times(default_scenario, default_flight):
    flight, log = default_flight
    groups = default_scenario.vehicle.groups
    times = {}
    for e, t, _, _ in log.time_events:
        event = flight.time_events[e]
        times.setdefault((event.kind, event.group), t)
    assert times, "no time event was recorded"
    checked = 0
    for (kind, g), t in times.items():
        group = groups[g]
        expected = {
            IGNITION: group.ignition_time_s,
            BURNOUT: group.burnout_time_s,
            SEPARATION: group.separation_time_s,
        }.get(kind)
        if expected is None:
            continue
        assert t == pytest.approx(expected, abs=1e-6), (kind, group.name)
        checked += 1
    # Everything due before the cutoff happened: boosters out, stages 1-2 out, stage 3 lit.
    t_end = float(flight.t)
    for g, group in enumerate(groups):
        for kind, t in (
            (IGNITION, group.ignition_time_s),
            (BURNOUT, group.burnout_time_s),
            (SEPARATION, group.separation_time_s),
        ):
            if t < t_end - 1e-6:
                assert (kind, g) in times, (kind, group.name)
    assert checked >= 7


def test_separation_drops_the_dry_mass(default_scenario, default_flight):
    flight, log = default_flight
    groups = default_scenario.vehicle.groups
    separations = [
        (flight.time_events[e].group, before - after)
        for e, _, before, after in log.time_events
        if flight.time_events[e].kind == SEPARATION
    ]
    assert len(separations) >= 3  # boosters, stage 1, stage 2
    for g, drop in separations:
        assert drop == pytest.approx(groups[g].dry_mass_kg, abs=1e-9), groups[g].name


def test_mass_at_burnout_is_the_analytic_mass(default_scenario, default_flight):
    """Mass flow depends on time only, and RK4 on steps that end at every breakpoint
    integrates a piecewise-linear flow exactly: m(t) is the propellant bookkeeping."""
    flight, log = default_flight
    vehicle = default_scenario.vehicle
    groups = vehicle.groups
    fairing_t = [t for kind, t, _, _ in log.state_events if kind == FAIRING]
    checked = 0
    for e, t, before, _ in log.time_events:
        event = flight.time_events[e]
        if event.kind != BURNOUT:
            continue
        mass = vehicle.liftoff_mass_kg
        for group in groups:
            if group.ignition_time_s < t:
                burned_for = min(t, group.burnout_time_s) - group.ignition_time_s
                if group.table_time_s is None:
                    mass -= group.mass_flow_kg_s * burned_for
                else:
                    assert burned_for == pytest.approx(group.burn_time_s, abs=1e-9)
                    mass -= group.propellant_kg
            if group.separation_time_s < t - 1e-9:
                mass -= group.dry_mass_kg
        if fairing_t and fairing_t[0] < t:
            mass -= vehicle.fairing_mass_kg
        assert before == pytest.approx(mass, rel=1e-12), groups[event.group].name
        checked += 1
    assert checked >= 3


def test_separation_delay_and_coast_split_the_timeline(default_scenario):
    """Burnout, separation and the next ignition are distinct events when a separation
    delay and a coast lie between them; each happens at its own time."""
    spec = default_scenario.vehicle_spec
    booster = replace(spec.boosters[0], separation_delay_s=3.0)
    stages = (spec.stages[0], replace(spec.stages[1], coast_before_s=4.0), *spec.stages[2:])
    vehicle_spec = replace(spec, boosters=(booster,), stages=stages)
    scenario = build_scenario(vehicle_spec, default_scenario.mission_spec)
    flight, log = _fly(scenario, t_max=130.0)
    groups = scenario.vehicle.groups
    seen = {
        (flight.time_events[e].kind, flight.time_events[e].group): (t, before - after)
        for e, t, before, after in log.time_events
    }
    b = next(i for i, g in enumerate(groups) if not g.is_stage)
    assert seen[(BURNOUT, b)][0] == pytest.approx(groups[b].burnout_time_s, abs=1e-6)
    assert seen[(SEPARATION, b)][0] == pytest.approx(groups[b].burnout_time_s + 3.0, abs=1e-6)
    assert seen[(SEPARATION, b)][1] == pytest.approx(groups[b].dry_mass_kg, abs=1e-9)
    assert seen[(IGNITION, 1)][0] == pytest.approx(groups[0].separation_time_s + 4.0, abs=1e-6)


# ---------------------------------------------------------------------------- state events


def test_fairing_jettison_at_its_altitude(default_scenario):
    spec = default_scenario.vehicle_spec
    fairing = FairingSpec(mass_kg=spec.fairing.mass_kg, jettison_altitude_km=110.0)
    scenario = build_scenario(replace(spec, fairing=fairing), default_scenario.mission_spec)
    _, log = _fly(scenario)
    events = [e for e in log.state_events if e[0] == FAIRING]
    assert len(events) == 1
    _, _, before, after = events[0]
    assert abs(_altitude(scenario, before) - 110e3) < 1e-3
    assert before[6] - after[6] == pytest.approx(scenario.vehicle.fairing_mass_kg, abs=1e-9)


def test_fairing_jettison_at_its_time(default_scenario, default_flight):
    flight, log = default_flight
    jettison = [
        (t, before - after)
        for e, t, before, after in log.time_events
        if flight.time_events[e].kind == JETTISON
    ]
    assert len(jettison) == 1
    t, drop = jettison[0]
    assert t == pytest.approx(default_scenario.vehicle_spec.fairing.jettison_time_s, abs=1e-6)
    assert drop == pytest.approx(default_scenario.vehicle.fairing_mass_kg, abs=1e-9)


def test_vertical_rise_ends_at_its_altitude(default_scenario, default_flight):
    _, log = default_flight
    events = [e for e in log.state_events if e[0] == RISE_END]
    assert len(events) == 1
    _, _, y, _ = events[0]
    mission = default_scenario.mission_spec
    site_altitude = _altitude(default_scenario, default_scenario.initial_state)
    assert site_altitude == pytest.approx(mission.launch_site.altitude_m, abs=1e-6)
    expected = site_altitude + mission.ascent.vertical_rise_altitude_m
    assert abs(_altitude(default_scenario, y) - expected) < 1e-3


def test_vertical_rise_holds_the_pitch(default_scenario):
    """During the rise the command is ignored: two different pitches fly the same."""
    a, _ = _fly(default_scenario, pitch=0.0, t_max=2.0)
    b, _ = _fly(default_scenario, pitch=1.0, t_max=2.0)
    assert a.rising and b.rising
    np.testing.assert_array_equal(a.y, b.y)


def test_cutoff_at_the_target_energy(default_scenario, default_flight):
    flight, log = default_flight
    assert flight.cut_off and not flight.crashed
    events = [e for e in log.state_events if e[0] == CUTOFF]
    assert len(events) == 1
    target = default_scenario.mission_spec.target
    energy_target = -WGS84_GM / (2.0 * (WGS84_A + target.altitude_km * 1e3))
    y = flight.y
    assert abs(_energy(y) / energy_target - 1.0) < 1e-9
    # The engines are off and stay off.
    assert all(a == 0.0 for a in flight.params.active)
    t, y = float(flight.t), flight.y.copy()
    flight.advance(5.0, Steering(PITCH))
    assert flight.t == t
    np.testing.assert_array_equal(flight.y, y)


def test_aim_cuts_the_engine_off_at_a_lower_energy(default_scenario):
    """Guidance's abort to a lower orbit (Flight.aim): the cutoff comes at the aimed
    energy, a 412 km circular orbit's (vis-viva, -mu / 2a), to 1e-9 as at the target's; a
    flight already above the aimed energy is cut off at once, where it is."""
    rescue = -WGS84_GM / (2.0 * (WGS84_A + 412e3))
    flight, _ = _fly(default_scenario, t_max=200.0)
    flight.aim(rescue)
    assert not flight.cut_off and _energy(flight.y) < rescue
    while not (flight.cut_off or flight.crashed):
        flight.advance(1.0, Steering(PITCH))
    assert flight.cut_off and not flight.crashed
    assert abs(_energy(flight.y) / rescue - 1.0) < 1e-9
    late, _ = _fly(default_scenario, t_max=200.0)
    t, y = float(late.t), late.y.copy()
    late.aim(_energy(y) - 1.0)
    assert late.cut_off and late.t == t
    np.testing.assert_array_equal(late.y, y)
    assert all(a == 0.0 for a in late.params.active)


def test_aim_in_a_batch_moves_only_its_rows_and_a_restart_takes_the_target_again(
    default_scenario,
):
    vehicle = default_scenario.vehicle
    batch = Flight(default_scenario, ops=ARRAY)
    batch.start([vehicle] * 3)
    rescue = -WGS84_GM / (2.0 * (WGS84_A + 412e3))
    batch.aim(rescue, rows=np.array([1]))
    target = default_scenario.target_energy
    np.testing.assert_array_equal(batch.cutoff_energy, [target, rescue, target])
    while not np.all(batch.cut_off | batch.crashed):
        batch.advance(1.0, Steering(np.full(3, PITCH)))
    energies = [_energy(batch.y[i]) for i in range(3)]
    np.testing.assert_allclose(energies, [target, rescue, target], rtol=1e-9)
    batch.restart(np.array([1]), [vehicle])
    np.testing.assert_array_equal(batch.cutoff_energy, [target] * 3)


# ---------------------------------------------------------------------------- Kepler coast


def test_kepler_coast_conserves_energy_and_angular_momentum(vacuum_scenario):
    """After cutoff in vacuum, no J2: one orbital period of RK4 steps of the flight's own
    right-hand side. RK4's energy error is O(h^4): at h = 10 s (~570 steps per period) the
    drift stays below 1e-9 relative, and halving h cuts it by at least 8 (2^4 = 16 ideal)."""
    flight, _ = _fly(vacuum_scenario)
    assert flight.cut_off
    rhs = flight.rhs(flight.params, Steering(PITCH), False, SCALAR)
    a = vacuum_scenario.target_semi_major_axis_m
    period = 2.0 * math.pi * math.sqrt(a**3 / WGS84_GM)
    e0 = _energy(flight.y)
    h0 = np.cross(flight.y[:3], flight.y[3:6])
    drifts = []
    for step in (20.0, 10.0):
        y, t = flight.y.copy(), float(flight.t)
        worst = 0.0
        for _ in range(round(period / step)):
            y = rk4_step(rhs, t, y, step)
            t += step
            worst = max(worst, abs(_energy(y) / e0 - 1.0))
        drifts.append(worst)
        assert y[6] == flight.y[6]  # no mass flow on the coast
    np.testing.assert_allclose(np.cross(y[:3], y[3:6]), h0, rtol=1e-9)
    assert drifts[1] < 1e-9
    assert drifts[0] / drifts[1] > 8.0


# ---------------------------------------------------------------------------- batch


def test_batch_of_three_equals_three_scalar_flights(default_scenario):
    dispersions = [
        Dispersion(),
        Dispersion(
            thrust=(1.01, 0.99, 1.0, 1.02),
            isp=(1.0, 1.003, 0.998, 1.0),
            dry_mass=1.01,
            drag=0.95,
            density=1.05,
        ),
        Dispersion(
            thrust=(0.99, 1.01, 1.01, 0.98),
            isp=(0.997, 1.0, 1.0, 1.004),
            dry_mass=0.99,
            drag=1.05,
            density=0.96,
        ),
    ]
    vehicles = [default_scenario.vehicle_with(d) for d in dispersions]
    winds = [(0.0, 0.0), (8.0, -3.0), (-5.0, 6.0)]
    pitches = np.radians([20.0, 25.0, 15.0])
    batch = Flight(default_scenario, ARRAY, dispersed_wind=True)
    batch.start(vehicles, winds)
    singles = []
    for vehicle, wind in zip(vehicles, winds, strict=True):
        single = Flight(default_scenario, SCALAR, dispersed_wind=True)
        single.start([vehicle], [wind])
        singles.append(single)
    steps = 0
    while not np.all(batch.cut_off | batch.crashed) and steps < 450:
        batch.advance(1.0, Steering(pitches))
        for i, single in enumerate(singles):
            single.advance(1.0, Steering(float(pitches[i])))
        steps += 1
        if steps % 25 == 0 or np.any(batch.cut_off):
            _compare(batch, singles)
    _compare(batch, singles)
    assert batch.cut_off.sum() >= 2  # event location on a subset of the batch was exercised
    assert len({float(s.t) for s in singles}) == 3  # the three flights really differ


def _compare(batch, singles):
    for i, single in enumerate(singles):
        for part in (slice(0, 3), slice(3, 6), slice(6, 7)):
            difference = np.linalg.norm(batch.y[i, part] - single.y[part])
            assert difference <= 1e-12 * np.linalg.norm(single.y[part]), (i, part, batch.t[i])
        assert batch.t[i] == pytest.approx(single.t, rel=1e-12, abs=1e-12)
        assert bool(batch.cut_off[i]) == single.cut_off
        assert bool(batch.rising[i]) == single.rising
        assert bool(batch.fairing_on[i]) == single.fairing_on
        assert [bool(d[i]) for d in batch.event_done] == list(single.event_done)


# ---------------------------------------------------------------------------- imports


def test_physics_package_imports_neither_gymnasium_nor_torch():
    files = sorted(PHYSICS_DIR.glob("*.py"))
    assert len(files) >= 10
    forbidden = {"gymnasium", "gym", "torch", "stable_baselines3"}
    for path in files:
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:  # relative: inside the package, or up into ascentgym.envs
                    assert node.level == 1, f"{path.name}: imports outside envs/physics"
                    continue
                names = [node.module or ""]
            else:
                continue
            for name in names:
                assert name.split(".")[0] not in forbidden, f"{path.name} imports {name}"
                assert not name.startswith("ascentgym.envs.") or name.startswith(
                    "ascentgym.envs.physics"
                ), f"{path.name} imports {name}"


def test_importing_the_flight_does_not_load_torch():
    code = "import sys, ascentgym.envs.physics.flight; print('torch' in sys.modules)"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert result.stdout.strip() == "False", result.stdout + result.stderr


def test_timed_vertical_rise_ends_at_its_time():
    from ascentgym.baselines.optimal.phases import optimisation_start

    spec = load_experiment(None, ["mission.ascent.vertical_rise_time_s=3.25"])
    scenario = build_scenario(spec.vehicle, spec.mission)
    flight = Flight(scenario)
    flight.start([scenario.vehicle])
    flight.advance(3.0, Steering(0.0))  # a pitch command that the rise must ignore
    assert flight.rising
    up = scenario.body.up(*flight.y[:3].tolist(), SCALAR)
    velocity = flight.y[3:6] - scenario.body.surface_velocity(flight.y[:3])
    assert float(np.dot(velocity, up)) / float(np.linalg.norm(velocity)) > 0.999
    flight.advance(1.0, Steering(0.0))
    assert not flight.rising
    t0, y0 = optimisation_start(scenario)
    assert t0 == pytest.approx(3.25, abs=1e-9)
    assert y0[6] < scenario.initial_state[6]  # propellant burned during the rise


@pytest.mark.parametrize("batch", [False, True])
def test_a_fast_dive_is_located_at_the_ground_inside_the_atmosphere_model(default_scenario, batch):
    """A flight 300 m up sinking at 1.5 km/s: one 1 s RK4 step would evaluate stages
    ~1.2 km underground, below the 1976 atmosphere's -500 m floor. Sub-steps are shortened
    in a dive, so the impact is located (crashed, at the ground) with no range error."""
    ops = ARRAY if batch else SCALAR
    flight = Flight(default_scenario, ops)
    flight.start([default_scenario.vehicle] * (2 if batch else 1))
    state = np.array(flight.y, dtype=float).reshape(-1, 7)
    r = state[0, :3]
    up = r / np.linalg.norm(r)
    state[:, :3] = r + 300.0 * up
    state[:, 3:6] = -1500.0 * up
    flight.y = state if batch else state[0]
    flight.rising = np.zeros(2, dtype=bool) if batch else False
    flight.advance(1.0, Steering(0.0))
    assert np.all(flight.crashed)
    for row in np.atleast_2d(flight.y):
        assert abs(_altitude(default_scenario, row)) < 1.0
    assert np.all(np.asarray(flight.t) == pytest.approx(300.0 / 1500.0, rel=0.05))
