"""Each dispersed flight's own optimum, the yardstick of issue 15, and the evaluation
that judges the guidance laws against it.

* The nominal draw's own optimum is the nominal optimum (the indirect method's, 478.97 kg).
* The rebuilt draw is the env's: the vehicle and the air velocity a dispersed ``Ascent-v0``
  flies for a seed are those of :func:`flight_scenario` for that seed.
* A draw's own optimum replayed open loop in that draw's env is a flight inside the
  mission's tolerances that keeps the optimum's mass to 0.5 % (issue 3's replay bound,
  as ``tests/test_open_loop.py`` holds the nominal optimum to).
* The wind's first-order term from the costates agrees with the direct method's
  windy-minus-calm difference (same mesh on both, so the mesh error cancels).
* The optima are cached: a second evaluation solves none.
* Batched and one-at-a-time dispersed evaluations give the same figures (to the rounding
  of torch's float32 layers on a batch).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import ascentgym.envs.registration  # noqa: F401  (registers the envs)
import gymnasium as gym
import numpy as np
import pytest
from ascentgym.agents.evaluate import Reference, evaluate_law
from ascentgym.agents.own_optimum import (
    OwnOptimumCache,
    flight_scenario,
    flight_solution,
    solve_flight_optimum,
    wind_sensitivity_kg,
)
from ascentgym.agents.ppo_policy import PPOGuidance
from ascentgym.agents.run_folder import BEST, load_run_spec
from ascentgym.baselines.guidance.open_loop import OpenLoopOptimum
from ascentgym.baselines.guidance.policy import fly
from ascentgym.baselines.optimal.indirect_ascent import solve_indirect
from ascentgym.baselines.optimal.plan import make_plan
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics.backend import SCALAR
from ascentgym.envs.physics.dynamics import AscentDynamics
from ascentgym.experiments import EXPERIMENTS_DIR

#: The nominal optimum of the default mission by the indirect method (README), kg.
NOMINAL_OPTIMUM_KG = 478.971
CALM = ["dispersions.wind_speed_sigma_mps=0.0"]
NO_DISPERSION = [
    f"dispersions.{name}_sigma=0.0" for name in ("thrust", "isp", "dry_mass", "drag", "density")
] + CALM
SEED = 1_000_001  #: an evaluation episode (EVAL_SEED + 1): 3.8 m/s peak wind


@pytest.fixture(scope="module")
def nominal():
    spec = load_experiment(None)
    scenario = gym.make("ascentgym/Ascent-v0", experiment=spec).unwrapped.task.scenario
    return spec, scenario, solve_indirect(scenario)


def vehicle_figures(vehicle) -> list:
    """What a draw scales, per group and for the vehicle."""
    groups = [
        (g.thrust_vac_n, g.mass_flow_kg_s, g.isp_vac_s, g.dry_mass_kg, g.burn_time_s)
        for g in vehicle.groups
    ]
    return [*groups, vehicle.drag_scale, vehicle.density_scale, vehicle.liftoff_mass_kg]


def dispersed_env(overrides=()):
    return gym.make("ascentgym/Ascent-v0", overrides=["dispersions.enabled=true", *overrides])


def test_the_nominal_draws_own_optimum_is_the_nominal_optimum(nominal):
    _, scenario, shooting = nominal
    spec = load_experiment(None, NO_DISPERSION)
    drawn = flight_scenario(spec, scenario, SEED)
    assert vehicle_figures(drawn.vehicle) == vehicle_figures(scenario.vehicle)
    assert drawn.wind is None
    own = solve_flight_optimum(shooting, drawn, SEED)
    assert own.method == "indirect" and own.converged
    assert own.final_mass_kg == pytest.approx(shooting.final_mass_kg, abs=1e-6)
    assert own.final_mass_kg == pytest.approx(NOMINAL_OPTIMUM_KG, abs=1e-3)
    assert own.dv_gap_mps(shooting.final_mass_kg) == pytest.approx(0.0, abs=1e-6)


def test_the_rebuilt_draw_is_the_one_the_env_flies(nominal):
    spec, scenario, _ = nominal
    env = dispersed_env()
    env.reset(seed=SEED)
    flight = env.unwrapped.task.flight
    drawn = flight_scenario(spec, scenario, SEED)
    assert vehicle_figures(drawn.vehicle) != vehicle_figures(scenario.vehicle)
    for g, group in enumerate(drawn.vehicle.groups):
        assert flight.params.thrust_vac_n[g] == group.thrust_vac_n
        assert flight.params.mass_flow_kg_s[g] == group.mass_flow_kg_s
        assert flight.dry_mass[g] == group.dry_mass_kg
    assert flight.params.drag_scale == drawn.vehicle.drag_scale
    assert flight.params.density_scale == drawn.vehicle.density_scale
    rebuilt = AscentDynamics.for_scenario(drawn)
    r0 = scenario.initial_state[:3]
    for altitude_m in (0.0, 1e3, 7e3, 12e3, 13.7e3, 35e3, 60e3):
        x, y, z = (r0 * (1.0 + altitude_m / np.linalg.norm(r0))).tolist()
        h = scenario.body.altitude(x, y, z, SCALAR)
        flown = flight.dynamics.air_velocity(x, y, z, h, flight.params, SCALAR)
        assert rebuilt.air_velocity(x, y, z, h, flight.params, SCALAR) == pytest.approx(
            flown, abs=1e-9
        )
    assert max(abs(np.array(flown))) > 0.0


def test_a_draws_own_optimum_replayed_in_its_env_is_within_the_replay_bound(nominal):
    _, scenario, shooting = nominal
    spec = load_experiment(None, CALM)
    drawn = flight_scenario(spec, scenario, SEED)
    method, solution, mass, _ = flight_solution(shooting, drawn)
    assert method == "indirect"
    assert abs(mass - shooting.final_mass_kg) > 1.0  # a draw unlike the nominal flight
    plan = make_plan(drawn, solution)
    info = fly(dispersed_env(CALM), OpenLoopOptimum(plan.times_s, plan.pitch_rad), SEED).info
    assert info["cut_off"] and info["is_success"]
    assert info["final_mass_kg"] == pytest.approx(mass, rel=5e-3)


@pytest.mark.slow
def test_the_wind_term_from_the_costates_matches_the_direct_method(nominal):
    pytest.importorskip("casadi")
    from ascentgym.baselines.optimal.direct import solve_direct

    spec, scenario, shooting = nominal
    windy = flight_scenario(spec, scenario, SEED)
    calm = replace(windy, wind=None)
    method, solution, mass, _ = flight_solution(shooting, windy)
    assert method == "indirect+wind_adjoint"
    adjoint = wind_sensitivity_kg(solution, windy)
    assert mass == solution.final_mass_kg + adjoint
    plan = make_plan(calm, solution)

    def direct(s):
        pitch = lambda t: float(np.interp(t, plan.times_s, plan.pitch_rad))  # noqa: E731
        return solve_direct(s, intervals_per_phase=10, guess_pitch=pitch).final_mass_kg

    difference = direct(windy) - direct(calm)
    assert abs(difference) > 0.01  # the wind matters on this draw, if little
    assert adjoint == pytest.approx(difference, abs=2e-3)


def test_the_optima_are_cached_per_experiment_and_seed(nominal, tmp_path):
    _, scenario, shooting = nominal
    spec = load_experiment(None, CALM)
    seeds = [SEED, SEED + 1]
    first = OwnOptimumCache(spec, tmp_path)
    solved = first.optima(shooting, scenario, seeds)
    assert first.solved == 2 and all(o.converged for o in solved)
    again = OwnOptimumCache(spec, tmp_path)
    assert again.optima(shooting, scenario, seeds[::-1]) == solved[::-1]
    assert again.solved == 0
    other = OwnOptimumCache(load_experiment(None, [*CALM, "dispersions.drag_sigma=0.1"]),
                            tmp_path)
    assert other.path != first.path


def test_batched_and_one_at_a_time_dispersed_evaluations_agree(nominal):
    _, scenario, shooting = nominal
    folder = EXPERIMENTS_DIR / "pretrained" / "default"
    spec = load_run_spec(folder)
    law = PPOGuidance.load(folder / BEST)
    reference = Reference(scenario, shooting.final_mass_kg, 300.0, None)
    runs = [
        evaluate_law(law, spec, reference, 3, True, seed=SEED, batched=batched)
        for batched in (True, False)
    ]
    batched, single = (run.episodes for run in runs)
    # The env copies fly as single envs to round-off (tests/test_copies_roundoff.py);
    # torch's float32 layers on a batch round differently from one row, and over a whole
    # flight that grows to 2.5e-6 relative in the orbit errors (2 mm of perigee, measured
    # with the policy shipped for issue 15; 1e-9 with the one before).
    assert [e["success"] for e in batched] == [e["success"] for e in single]
    for one, other in zip(batched, single, strict=True):
        assert one == pytest.approx(other, rel=1e-5, abs=1e-5)
    flown = runs[0].figures["dispersed"]
    assert flown["seed"] == SEED and flown["episodes"] == 3
    assert math.isfinite(flown["decision_time_us_median"])


def test_evaluate_reports_the_own_optimum_gaps_and_its_seed(tmp_path, monkeypatch, capsys):
    from ascentgym.cli.main import main

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    command = ["evaluate", "--pretrained", "default", "--laws", "ppo", "--episodes", "2",
               "--dispersions", "--seed", str(SEED), "--out", str(tmp_path / "out"), "--json"]
    summaries = []
    for _ in range(2):
        assert main(command) == 0
        summaries.append(json.loads(capsys.readouterr().out))
    first, second = summaries
    assert first["seed"] == SEED and first["own_optima"]["solved"] == 2
    assert second["own_optima"]["solved"] == 0  # the second evaluation reads the cache
    assert second["own_optima"]["cache"].startswith(str(tmp_path / "cache" / "ascentgym"))
    dispersed = first["laws"]["ppo"]["dispersed"]
    for key in ("own_optimum_dv_gap_mps_mean", "own_optimum_dv_gap_mps_p95",
                "own_optimum_dv_gap_mps_max", "success_rate", "decision_time_us_median",
                "dv_gap_mps_mean", "perigee_above_450km_rate"):
        assert key in dispersed, key
    assert dispersed["seed"] == SEED and dispersed["episodes"] == 2
    timings = ("decision", "episodes_wall")
    again = second["laws"]["ppo"]["dispersed"]
    assert {k: v for k, v in again.items() if not k.startswith(timings)} == {
        k: v for k, v in dispersed.items() if not k.startswith(timings)
    }
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"seeded {SEED} + k" in report and "own_optimum_gaps.png" in report
    assert (tmp_path / "out" / "own_optimum_gaps.png").is_file()
