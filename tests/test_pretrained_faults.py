"""The second shipped policy, ``experiments/pretrained/faults`` (issue 18): the default
recipe with ``training.faults = true`` (``experiments/imaging_500km_40deg_faults.toml``,
seed 0), the run folder without its checkpoint and TensorBoard logs.

It is shipped so that ``ascentgym evaluate --pretrained faults`` reproduces docs/faults.md's
row, not because it is better: under faults it saves 29.4 % of 500 flights (the default
policy 30.8 %). Here: it is the run of that file, it flies the nominal figures it was
shipped with, and it meets the nominal targets the default policy meets (perigee and
apogee within 5 km of 500 km, inclination within 0.1 deg of 40 deg, a delta-v gap of at
most 15 m/s to the Euler-Lagrange optimum).
"""

from __future__ import annotations

import json

import pytest
from ascentgym.agents.evaluate import evaluate_policy_nominal
from ascentgym.agents.run_folder import BEST, load_run_spec
from ascentgym.cli.evaluate import pretrained_dir
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics.schema import to_dict
from ascentgym.experiments import EXPERIMENTS_DIR

FAULTS = pretrained_dir("faults")


@pytest.fixture(scope="module")
def nominal():
    spec = load_run_spec(FAULTS)
    return spec, evaluate_policy_nominal(FAULTS / BEST, spec)


def test_it_is_the_run_of_the_faults_experiment(nominal):
    spec, _ = nominal
    experiment = load_experiment(EXPERIMENTS_DIR / "imaging_500km_40deg_faults.toml")
    assert to_dict(spec) == to_dict(experiment)
    assert spec.training.faults and not spec.faults.enabled
    for name in ("model.zip", "vecnormalize.pkl", "metrics.json", "best/figures.json"):
        assert (FAULTS / name).is_file(), name
    assert (FAULTS / BEST / "model.zip").stat().st_size < 1_000_000, "keep it small for git"


def test_it_flies_its_shipped_figures_inside_the_nominal_targets(nominal):
    _, figures = nominal
    shipped = json.loads((FAULTS / BEST / "figures.json").read_text())
    for key in ("final_mass_kg", "perigee_altitude_km", "apogee_altitude_km",
                "inclination_deg"):
        assert figures[key] == pytest.approx(shipped[key], rel=1e-9, abs=1e-9), key
    assert abs(figures["perigee_altitude_km"] - 500.0) <= 5.0
    assert abs(figures["apogee_altitude_km"] - 500.0) <= 5.0
    assert abs(figures["inclination_deg"] - 40.0) <= 0.1
    assert figures["dv_gap_mps"] <= 15.0
