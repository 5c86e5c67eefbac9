"""The PPO policy shipped in ``experiments/pretrained/default`` on the default mission.

The folder is the training run of the default experiment (seed 0), without its checkpoint
and TensorBoard logs; the shipped policy is the run's best model, ``best/`` (of its
evaluations every 100 k steps, the one inside the tolerances on the nominal flight with the
highest score on 64 dispersed episodes of the selection's own seeds), which
``ascentgym evaluate --pretrained default`` flies.

Issue 4's nominal targets, evaluated deterministically: perigee and apogee within 5 km of
500 km, inclination within 0.1 deg of 40 deg, and a delta-v gap to the Euler-Lagrange
optimum (the indirect method's, which the evaluator uses) of at most 15 m/s (issue 15's
target; issue 4's was 50 m/s). The shipped
``best/figures.json`` must also be what the policy flies today (same config, same seed,
same figures).
"""

from __future__ import annotations

import json

import pytest
from ascentgym.agents.evaluate import evaluate_policy_nominal
from ascentgym.agents.run_folder import BEST, load_run_spec
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics.schema import to_dict
from ascentgym.experiments import EXPERIMENTS_DIR

PRETRAINED = EXPERIMENTS_DIR / "pretrained" / "default"
SHIPPED = PRETRAINED / BEST


@pytest.fixture(scope="module")
def nominal():
    spec = load_run_spec(PRETRAINED)
    return spec, evaluate_policy_nominal(SHIPPED, spec)


def test_the_shipped_run_is_complete():
    for name in ("model.zip", "vecnormalize.pkl", "config.json", "provenance.json",
                 "metrics.json", "learning_curve.csv", "evaluations.csv",
                 "best/model.zip", "best/vecnormalize.pkl", "best/figures.json"):
        assert (PRETRAINED / name).is_file(), name
    for model in (PRETRAINED / "model.zip", SHIPPED / "model.zip"):
        assert model.stat().st_size < 1_000_000, "keep it small for git"
    metrics = json.loads((PRETRAINED / "metrics.json").read_text())
    assert metrics["best"] == json.loads((SHIPPED / "figures.json").read_text())


def test_it_was_trained_on_the_default_experiment(nominal):
    """The shipped run's resolved config is the default experiment file's, key for key."""
    spec, _ = nominal
    assert to_dict(spec) == to_dict(load_experiment())


def test_it_flies_the_figures_it_was_shipped_with(nominal):
    _, figures = nominal
    shipped = json.loads((SHIPPED / "figures.json").read_text())
    for key in ("final_mass_kg", "perigee_altitude_km", "apogee_altitude_km",
                "inclination_deg"):
        assert figures[key] == pytest.approx(shipped[key], rel=1e-9, abs=1e-9), key


def test_it_meets_the_nominal_perigee_and_apogee_targets(nominal):
    _, figures = nominal
    assert abs(figures["perigee_altitude_km"] - 500.0) <= 5.0
    assert abs(figures["apogee_altitude_km"] - 500.0) <= 5.0


def test_it_meets_the_nominal_inclination_target(nominal):
    _, figures = nominal
    assert abs(figures["inclination_deg"] - 40.0) <= 0.1


def test_its_delta_v_gap_to_the_optimum_is_at_most_15_mps(nominal):
    """Issue 15's nominal target."""
    _, figures = nominal
    assert figures["dv_gap_mps"] <= 15.0


def test_the_best_model_callback_keeps_a_policy_that_reaches_the_orbit(nominal, tmp_path):
    """BestModelCallback (training.eval_every_steps) on the shipped policy: it flies the
    same nominal figures as the evaluator, and saves it as best/ once; an equal flight
    later does not replace it."""
    from ascentgym.agents.best_model import BestModelCallback
    from ascentgym.agents.run_folder import EVALUATIONS_FILE, FIGURES_FILE, best_figures
    from ascentgym.agents.vec_adapter import AscentSB3VecEnv
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    spec, figures = nominal
    venv = VecMonitor(AscentSB3VecEnv(1, spec))
    normalizer = VecNormalize.load(str(SHIPPED / "vecnormalize.pkl"), venv)
    model = PPO.load(SHIPPED / "model.zip", env=normalizer, device="cpu")
    model.set_logger(configure(None, []))  # learn() would set one
    callback = BestModelCallback(spec, tmp_path, every_steps=1)
    callback.init_callback(model)
    first = callback.evaluate()
    for key in ("final_mass_kg", "perigee_altitude_km", "apogee_altitude_km"):
        assert first[key] == pytest.approx(figures[key], rel=1e-9), key
    assert first["success"]
    assert (tmp_path / BEST / "model.zip").is_file()
    assert best_figures(tmp_path) == json.loads(json.dumps(first))
    saved = (tmp_path / BEST / FIGURES_FILE).stat().st_mtime_ns
    callback.evaluate()
    assert (tmp_path / BEST / FIGURES_FILE).stat().st_mtime_ns == saved
    assert len((tmp_path / EVALUATIONS_FILE).read_text().splitlines()) == 3  # header + 2


def test_compare_shows_the_shipped_best_model(capsys):
    from ascentgym.cli.main import main

    assert main(["compare", str(PRETRAINED), "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)["runs"]
    shipped = json.loads((SHIPPED / "figures.json").read_text())
    assert row["best_final_mass_kg"] == shipped["final_mass_kg"]
    assert row["best_timesteps"] == shipped["timesteps"]
