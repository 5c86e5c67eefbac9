"""m*(t), the optimal final mass from a flown state (ascentgym.baselines.optimal.mass_to_go).

Bellman's principle of optimality: along the optimum's own flight (its open-loop replay),
the optimum from every later state is the optimum itself. Along any other flight m*(t)
can only fall, and never rises above the optimum. Both are checked on the default
mission: the replay of the indirect optimum, and the shipped PPO policy's flight.
"""

from __future__ import annotations

import itertools
import json

import pytest
from ascentgym.agents.evaluate import make_env, reference_optimum
from ascentgym.agents.ppo_policy import PPOGuidance
from ascentgym.agents.run_folder import load_run_spec
from ascentgym.baselines.guidance.policy import fly
from ascentgym.baselines.optimal.phases import optimisation_start
from ascentgym.cli.main import main
from ascentgym.experiments import EXPERIMENTS_DIR

pytest.importorskip("casadi")
from ascentgym.baselines.optimal.mass_to_go import optimal_mass_to_go

PRETRAINED = EXPERIMENTS_DIR / "pretrained" / "default"
SHIPPED = PRETRAINED / "best"  # the shipped policy: the run's best model


@pytest.fixture(scope="module")
def reference():
    return reference_optimum(load_run_spec(PRETRAINED))


def test_along_the_optimum_the_optimum_stays_reachable(reference):
    found = optimal_mass_to_go(reference.scenario, reference.record, [60.0, 180.0])
    assert len(found) == 2 and found[0].time_s >= 60.0 and found[1].time_s >= 180.0
    for m in found:
        assert m.converged, m.message
        assert m.final_mass_kg == pytest.approx(reference.final_mass_kg, abs=0.05)


def test_along_another_flight_it_only_falls(reference):
    spec = load_run_spec(PRETRAINED)
    record = fly(make_env(spec), PPOGuidance.load(SHIPPED), seed=0)
    found = optimal_mass_to_go(reference.scenario, record, [30.0, 150.0, 270.0])
    assert all(m.converged for m in found), [m.message for m in found]
    masses = [m.final_mass_kg for m in found]
    assert masses[0] <= reference.final_mass_kg + 0.05
    assert all(later <= earlier + 0.05 for earlier, later in itertools.pairwise(masses))


def test_times_in_the_rise_move_to_its_end_and_the_end_is_skipped(reference):
    record = reference.record
    end = float(record.times[-1])
    rise_end_s, _ = optimisation_start(reference.scenario)
    # Where the solves start is the point here, not what they find: a few iterations
    # (the 500 a user gets took 35 s of the suite from the rise end).
    found = optimal_mass_to_go(reference.scenario, record, [0.0, end], max_iterations=3)
    assert len(found) == 1
    assert rise_end_s <= found[0].time_s < rise_end_s + 1.0


def test_evaluate_reports_it(tmp_path, capsys):
    assert main(["evaluate", "--pretrained", "default", "--laws", "ppo", "--mass-to-go",
                 "150", "--out", str(tmp_path), "--json"]) == 0
    (law,) = json.loads(capsys.readouterr().out)["laws"].values()
    assert [round(m["time_s"]) for m in law["mass_to_go"]] == [5, 150, 300]
    report = (tmp_path / "report.md").read_text()
    assert "## Where the mass goes" in report and "![](mass_to_go.png)" in report
    assert (tmp_path / "mass_to_go.png").stat().st_size > 10_000
    with pytest.raises(SystemExit) as stop:  # argparse: exit status 2, one line
        main(["evaluate", "--pretrained", "default", "--mass-to-go", "0"])
    assert stop.value.code == 2 and "must be above 0" in capsys.readouterr().err
