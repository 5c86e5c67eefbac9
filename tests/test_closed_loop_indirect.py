"""The closed-loop optimum re-planned by the indirect method's warm re-solve, inside the
env's action range (issue 15).

* A plan's commands are measured in the env's own action mapping: the nominal optimum is
  inside both frames' ranges (the default experiment's angle of attack of -60..60 deg,
  and -60..90 deg from the horizontal), and outside a range that cannot hold the
  steep flight after the rise (-60..60 deg from the horizontal).
* Flown under dispersions, every plan it keeps is inside the action range and it reaches
  the orbit, re-planning by the indirect method.
* The direct method plans inside a pitch range it is given (the env's action range as a
  path constraint), where the unbounded plan leaves it.
* The engines are sensed: the scales the law plans with are those of the burning groups'
  real thrust and flow, and a flight whose last stage burns 2 % hot, which the nominal
  engine made miss by 5.5 km, cuts off on the orbit.
"""

from __future__ import annotations

import math
from dataclasses import replace

import ascentgym.envs.registration  # noqa: F401  (registers the envs)
import gymnasium as gym
import numpy as np
import pytest
from ascentgym.agents.own_optimum import flight_draw
from ascentgym.baselines.guidance.closed_loop import (
    ClosedLoopOptimum,
    command_pitch_bounds,
    plan_command_range,
    planning_q_limit_pa,
    sensed_dispersion,
)
from ascentgym.baselines.guidance.policy import fly
from ascentgym.baselines.optimal.indirect_ascent import solve_indirect
from ascentgym.baselines.optimal.phases import timeline_phases
from ascentgym.baselines.optimal.plan import make_plan
from ascentgym.envs.physics.vehicle import Dispersion
from support import HORIZONTAL

NARROW_HORIZONTAL = (
    'env.pitch_reference="horizontal"',
    "env.pitch_min_deg=-60.0",
    "env.pitch_max_deg=60.0",
)
SEED = 1_000_000  #: the first evaluation episode


@pytest.fixture(scope="module")
def nominal():
    scenario = gym.make("ascentgym/Ascent-v0").unwrapped.task.scenario
    shooting = solve_indirect(scenario)
    return shooting, make_plan(scenario, shooting)


def task_of(overrides=()):
    env = gym.make("ascentgym/Ascent-v0", overrides=list(overrides))
    env.reset(seed=0)
    return env, env.unwrapped.task


@pytest.mark.parametrize(
    ("overrides", "inside"), [((), True), (HORIZONTAL, True), (NARROW_HORIZONTAL, False)]
)
def test_a_plans_commands_are_measured_in_the_envs_action_range(nominal, overrides, inside):
    _, plan = nominal
    _, task = task_of(overrides)
    low, high = plan_command_range(task, plan, 0.0)
    assert (-1.0 <= low and high <= 1.0) == inside
    if not inside:  # the steep flight after the rise (74 deg) against 60 deg at most
        assert high == pytest.approx(task.actions.command(plan.pitch_rad.max()))
        assert plan.pitch_rad.max() > task.actions.pitch_max_rad


def test_the_closed_loop_replans_indirectly_inside_the_action_range(nominal):
    shooting, _ = nominal
    law = ClosedLoopOptimum(initial=shooting)
    env = gym.make("ascentgym/Ascent-v0", overrides=["dispersions.enabled=true"])
    info = fly(env, law, seed=SEED).info
    assert info["cut_off"] and info["is_success"]
    kept = [r for r in law.replans if r.converged]
    assert kept and kept[0].trigger == "start"
    # Before max-q the q margin may send a re-plan to the direct method; elsewhere the
    # indirect warm re-solve plans at least 90 % of the time.
    for_q = [r for r in law.replans if "kPa" in r.message]
    assert all(r.time_s < 60.0 and r.method == "direct" for r in for_q)
    assert sum(r.method == "indirect" for r in kept) >= 0.9 * (len(law.replans) - len(for_q))
    for replan in kept:
        low, high = replan.command_range
        assert -1.0 <= low <= high <= 1.0


#: A draw on whose denser air the nominal optimum breaks the 100 kPa limit (100.7 kPa).
Q_SEED = 1_000_041


def test_plans_keep_a_margin_below_the_q_limit_that_a_denser_draw_needs(nominal):
    """The indirect optimum peaks at 91 kPa on the nominal air, above the 85 kPa margin:
    the first plan is then the direct method's at 85 kPa, and the draw stays below the
    limit; planned up to the limit itself, the flight breaks it."""
    shooting, plan = nominal
    assert 85e3 < plan.peak_dynamic_pressure_pa < 100e3
    env = gym.make("ascentgym/Ascent-v0", overrides=["dispersions.enabled=true"])
    law = ClosedLoopOptimum(initial=shooting)
    info = fly(env, law, seed=Q_SEED).info
    assert info["is_success"] and not info["envelope_violated"]
    first = law.replans[0]
    assert (first.trigger, first.method) == ("start", "direct")
    assert "the plan peaks at 9" in first.message  # the indirect plan, refused
    at_the_limit = ClosedLoopOptimum(initial=shooting, q_margin=1.0)
    assert fly(env, at_the_limit, seed=Q_SEED).info["envelope_violated"]
    with pytest.raises(ValueError, match="q_margin"):
        ClosedLoopOptimum(q_margin=1.5)


def test_a_replan_past_the_q_margin_holds_the_q_flown_now_never_above_the_limit():
    assert planning_q_limit_pa(100e3, 0.85, 60e3) == pytest.approx(85e3)
    assert planning_q_limit_pa(100e3, 0.85, 90e3) == pytest.approx(90.9e3)  # 1 % above it
    assert planning_q_limit_pa(100e3, 0.85, 104e3) == pytest.approx(100e3)


def test_the_direct_method_plans_inside_the_pitch_range_it_is_given(nominal):
    """From the nominal optimum's state at 300 s (the last stage, in vacuum), an angle of
    attack held above -40 deg: the unbounded re-plan flies down to about -44 deg, the
    bounded one stays inside and keeps less mass (a constraint that binds)."""
    from ascentgym.baselines.optimal.direct import solve_direct_from_state

    _, plan = nominal
    _, task = task_of(["env.pitch_min_deg=-40.0"])
    k = int(np.searchsorted(plan.times_s, 300.0))
    t0, y0 = float(plan.times_s[k]), plan.states[k]
    phases = timeline_phases(task.scenario.vehicle, t0)
    phases[0] = replace(phases[0], mass_drop_kg=0.0)

    def guess(t: float) -> float:
        return float(np.interp(t, plan.times_s, plan.pitch_rad))

    def solved(bounds):
        solution = solve_direct_from_state(
            task.scenario,
            y0,
            phases,
            10,
            guess,
            plan.final_time_s - phases[-1].start_s,
            pitch_bounds=bounds,
        )
        return solution, plan_command_range(task, make_plan(task.scenario, solution), t0)

    free, (free_low, _) = solved(None)
    bounded, (low, high) = solved(command_pitch_bounds(task))
    assert free_low < -1.05  # unbounded, it asks for a pitch the env would clip
    assert -1.0 <= low and high <= 1.0
    assert bounded.final_mass_kg < free.final_mass_kg


#: A draw whose last stage burns 2.0 % hot (thrust and flow): planned on the nominal
#: engine, the flight cut off 5.5 km eccentric.
HOT_SEED = 1_000_009


def test_the_engines_are_sensed_and_a_hot_last_stage_reaches_the_orbit(nominal):
    shooting, _ = nominal
    env = gym.make("ascentgym/Ascent-v0", overrides=["dispersions.enabled=true"])
    task = env.unwrapped.task
    draw, _ = flight_draw(task.spec, task.scenario, HOT_SEED)
    last = len(task.scenario.vehicle.stages) - 1
    assert draw.thrust[last] > 1.015
    law = ClosedLoopOptimum(initial=shooting)
    info = fly(env, law, seed=HOT_SEED).info
    assert info["is_success"]
    assert abs(info["perigee_error_m"]) < 1e3 and abs(info["apogee_error_m"]) < 1e3
    # What it planned the last stage with is that stage's draw; the boosters and the
    # first stage burned together, so they share their totals' scale.
    sensed = law._sensed
    assert sensed.thrust[last] == pytest.approx(draw.thrust[last], rel=1e-12)
    assert sensed.isp[last] == pytest.approx(draw.isp[last], rel=1e-12)


def test_sensed_scales_give_the_burning_groups_total_thrust_and_flow():
    """At 10 s the first stage and the boosters burn together: one scale for both, with
    which the nominal groups' total flow and vacuum thrust are the flight's; groups not
    burning keep what was known of them."""
    env = gym.make("ascentgym/Ascent-v0", overrides=["dispersions.enabled=true"])
    env.reset(seed=HOT_SEED)
    task = env.unwrapped.task
    for _ in range(10):
        env.step(np.zeros(1))
    nominal = task.scenario.vehicle
    params = task.flight.params
    burning = [g for g in range(len(nominal.groups)) if float(params.active[g]) > 0.0]
    assert len(burning) == 2
    known = Dispersion(thrust=(1.0, 1.1, 1.2, 1.0), isp=(1.0, 0.9, 0.8, 1.0))
    sensed = sensed_dispersion(nominal, task.flight, known)
    flow = sum(sensed.thrust[g] * nominal.groups[g].mass_flow_kg_s for g in burning)
    thrust = sum(sensed.thrust[g] * sensed.isp[g] * nominal.groups[g].thrust_vac_n for g in burning)
    assert flow == pytest.approx(sum(float(params.mass_flow_kg_s[g]) for g in burning))
    assert thrust == pytest.approx(sum(float(params.thrust_vac_n[g]) for g in burning))
    assert math.isclose(sensed.thrust[burning[0]], sensed.thrust[burning[1]])
    for g in set(range(4)) - set(burning):
        assert (sensed.thrust[g], sensed.isp[g]) == (known.thrust[g], known.isp[g])


def test_a_replan_that_fails_otherwise_is_counted_and_the_flight_flies_on(nominal, monkeypatch):
    """Under a thrust loss the direct method's guess may fly into the ground (the
    atmosphere model refuses the altitude): that re-plan fails like one that does not
    converge, it is not a traceback, and the last plan is flown on."""
    from ascentgym.envs.physics.atmosphere import AltitudeOutOfRangeError

    def falls(*_):
        raise AltitudeOutOfRangeError("altitude -8336 m is outside the range")

    shooting, _ = nominal
    law = ClosedLoopOptimum(initial=shooting)
    monkeypatch.setattr(law, "_indirect", falls)
    monkeypatch.setattr(law, "_direct", falls)
    info = fly(gym.make("ascentgym/Ascent-v0"), law, seed=0).info
    assert info["cut_off"] and law.replans and law.failures == len(law.replans)
    assert all("outside the range" in r.message for r in law.replans)


def test_a_plan_that_cannot_be_made_is_a_failed_replan(nominal, monkeypatch):
    """A solution whose plan cannot be built (a faulted flight's plan whose mass ratio
    gave ``math domain error`` in its delta-v budget) fails that method like a solve."""
    import ascentgym.baselines.guidance.closed_loop as closed_loop

    made = closed_loop.make_plan
    calls = []

    def first_only(*args):
        calls.append(1)
        if len(calls) > 1:  # the episode's nominal plan, then every re-plan's
            raise ValueError("math domain error")
        return made(*args)

    shooting, _ = nominal
    # Two failures in a row and it flies its last plan on (each failure costs an IPOPT
    # solve: re-planning to the end took 30 s of the suite).
    law = ClosedLoopOptimum(initial=shooting, max_failed_replans=2)
    monkeypatch.setattr(closed_loop, "make_plan", first_only)
    info = fly(gym.make("ascentgym/Ascent-v0"), law, seed=0).info
    assert info["cut_off"] and law.replans and law.failures == len(law.replans)
    assert all("math domain error" in r.message for r in law.replans)


def test_a_flight_that_cannot_reach_the_target_replans_to_the_rescue_orbit(nominal):
    """Strap-ons that do not ignite leave 500 km out of reach (3.35 s of stage 3 short,
    docs/faults.md): the first re-plan finds no plan to it, plans to the 412 km rescue
    orbit instead and aims the cutoff there. The flight is on it within the tolerances,
    and keeps the mass the optimum after that fault keeps on it (429.00 kg, `ascentgym
    optimal --fault no_ignition@0`) to 1 kg; without a [rescue] it keeps to the target."""
    no_ignition = [
        "faults.enabled=true",
        "faults.no_ignition_probability=1",
        "faults.thrust_loss_probability=0",
        "faults.late_separation_probability=0",
    ]
    shooting, _ = nominal
    rescue = "mission.rescue.circular_altitude_km=412.0"
    law = ClosedLoopOptimum(initial=shooting)
    env = gym.make("ascentgym/Ascent-v0", overrides=[*no_ignition, rescue])
    info = fly(env, law, seed=0).info
    assert info["fault_kind"] == "no_ignition" and law.aborted_s is not None
    assert info["is_rescued"] and info["cut_off"] and not info["is_success"]
    assert info["final_mass_kg"] == pytest.approx(429.0, abs=1.0)
    # The re-plan that turned: converged (on the rescue), after both target solves failed.
    (turned,) = [r for r in law.replans if r.time_s == law.aborted_s]
    assert turned.converged and turned.message.startswith("indirect: "), turned.message
    assert "; direct: " in turned.message and "rescue: " not in turned.message
    law = ClosedLoopOptimum(initial=shooting, max_failed_replans=2)
    fly(gym.make("ascentgym/Ascent-v0", overrides=no_ignition), law, seed=0)
    assert law.aborted_s is None and law.failures >= 1
