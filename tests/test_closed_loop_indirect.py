"""The closed-loop optimum re-planned by the indirect method's warm re-solve, inside the
env's action range (issue 15).

* A plan's commands are measured in the env's own action mapping: the nominal optimum is
  inside both frames' ranges (the default experiment's angle of attack of -60..60 deg,
  and -60..90 deg from the horizontal), and outside a range that cannot hold the
  steep flight after the rise (-60..60 deg from the horizontal).
* Flown under dispersions, every plan it keeps is inside the action range and it reaches
  the orbit, re-planning by the indirect method.
"""

from __future__ import annotations

import ascentgym.envs.registration  # noqa: F401  (registers the envs)
import gymnasium as gym
import pytest
from ascentgym.baselines.guidance.closed_loop import (
    ClosedLoopOptimum,
    plan_command_range,
    planning_q_limit_pa,
)
from ascentgym.baselines.guidance.policy import fly
from ascentgym.baselines.optimal.indirect_ascent import solve_indirect
from ascentgym.baselines.optimal.plan import make_plan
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
