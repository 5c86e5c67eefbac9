"""Faulted episodes judged: outcomes, rates and the gap to each faulted flight's optimum."""

from __future__ import annotations

import math

import pytest
from ascentgym.agents.faulted import faulted_figures, faulted_spread, outcome
from ascentgym.agents.own_optimum import FlightOptimum, OwnOptimumCache, faulted_flight
from ascentgym.baselines.optimal.indirect_ascent import solve_indirect
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics.constants import G0
from ascentgym.envs.physics.scenario import build_scenario

ISP = 315.0


def _info(success: bool, rescued: bool, kind: int = 0) -> dict:
    return {"is_success": success, "is_rescued": rescued, "fault_kind_index": kind,
            "fault_group_index": 0, "fault_time_s": 50.0, "fault_size": 0.5}


def _own(orbit: str, mass: float = 470.0) -> FlightOptimum:
    return FlightOptimum(1, mass, ISP, "indirect", 1.0, orbit != "lost", "", orbit)


def test_outcomes_rank_target_over_rescue():
    assert outcome(_info(True, False)) == "target"
    assert outcome(_info(False, True)) == "rescue"
    assert outcome(_info(False, False)) == "lost"
    assert outcome({"is_success": False}) == "lost"  # a mission without [rescue]


def test_the_gaps_are_taken_only_where_law_and_optimum_reach_the_same_orbit():
    on_target = faulted_figures({"final_mass_kg": 460.0}, _info(True, False), _own("target"))
    assert on_target["fault_optimum_dv_gap_mps"] == pytest.approx(
        G0 * ISP * math.log(470.0 / 460.0), rel=1e-12
    )
    rescued = faulted_figures({"final_mass_kg": 395.0}, _info(False, True), _own("rescue"))
    assert math.isnan(rescued["fault_optimum_dv_gap_mps"])
    assert rescued["fault_kind"] == "thrust_loss" and rescued["outcome"] == "rescue"
    # ... and on the rescue orbit where both reach only that.
    assert rescued["fault_optimum_rescue_dv_gap_mps"] == pytest.approx(
        G0 * ISP * math.log(470.0 / 395.0), rel=1e-12
    )
    for law, own in (((True, False), "rescue"), ((False, True), "target"),
                     ((False, True), "lost"), ((False, False), "rescue")):
        figures = faulted_figures({"final_mass_kg": 395.0}, _info(*law), _own(own))
        assert math.isnan(figures["fault_optimum_rescue_dv_gap_mps"]), (law, own)


def test_the_rates_count_each_outcome_and_the_optimum_is_checked():
    episodes = [
        faulted_figures({"final_mass_kg": 460.0}, _info(True, False, 0), _own("target")),
        faulted_figures({"final_mass_kg": 395.0}, _info(False, True, 1), _own("rescue")),
        faulted_figures({"final_mass_kg": 395.0}, _info(False, False, 1), _own("rescue")),
        faulted_figures({"final_mass_kg": 395.0}, _info(False, True, 2), _own("lost")),
    ]
    spread = faulted_spread(episodes)
    assert (spread["target_rate"], spread["rescue_rate"], spread["lost_rate"]) == (0.25, 0.5, 0.25)
    assert spread["saved_rate"] == 0.75
    assert spread["optimum_rescue_rate"] == 0.5 and spread["optimum_lost_rate"] == 0.25
    assert spread["fault_optimum_gap_episodes"] == 1
    assert spread["fault_optimum_rescue_gap_episodes"] == 1  # not the lost law's
    assert spread["fault_optimum_rescue_dv_gap_mps_mean"] == pytest.approx(
        G0 * ISP * math.log(470.0 / 395.0), rel=1e-12
    )
    assert spread["beats_optimum_orbit"] == 1  # a rescue where the optimum found none
    assert spread["by_fault"]["no_ignition"] == {
        "episodes": 2, "target_rate": 0.0, "rescue_rate": 0.5, "lost_rate": 0.5
    }


def test_faulted_optima_are_cached_by_seed_with_their_orbit(tmp_path):
    rescue = ["mission.rescue.circular_altitude_km=412.0"]  # docs/faults.md
    spec = load_experiment(None, rescue)
    scenario = build_scenario(spec.vehicle, spec.mission)
    nominal = solve_indirect(scenario)
    seeds = [1_000_003, 1_000_005]  # a booster group that does not ignite; a late stage 2
    kinds = [faulted_flight(load_experiment(None, [*rescue, "faults.enabled=true"]), scenario,
                            s)[2].kind
             for s in seeds]
    assert kinds == ["no_ignition", "late_separation"]
    cache = OwnOptimumCache(spec, tmp_path, faulted=True)
    solved = cache.optima(nominal, scenario, seeds)
    assert [o.orbit for o in solved] == ["rescue", "target"]
    again = OwnOptimumCache(spec, tmp_path, faulted=True)
    assert again.optima(nominal, scenario, seeds) == solved and again.solved == 0
    assert OwnOptimumCache(spec, tmp_path).path != cache.path  # not the dispersed optima


def test_the_picture_shows_a_rescue_and_a_large_thrust_loss_kept_on_target():
    from ascentgym.agents.faulted_picture import picture_cases

    def episode(seed, orbit, kind, size):
        return {"seed": seed, "fault_optimum_orbit": orbit, "fault_kind": kind,
                "fault_size": size}

    episodes = [episode(1, "target", "thrust_loss", 0.3), episode(2, "rescue", "no_ignition", 1),
                episode(3, "lost", "thrust_loss", 0.9), episode(4, "target", "thrust_loss", 0.6),
                episode(5, "rescue", "thrust_loss", 0.8)]
    assert picture_cases(episodes) == [2, 4]
    assert picture_cases(episodes[:1]) == []
