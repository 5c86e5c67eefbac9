"""Campaigns: sweeps and the Optuna search on a local Ray with tiny budgets."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest
from ascentgym.agents.campaign.trials import Trial, expand, parse_grid, toml_literal
from ascentgym.agents.campaign.tune import objective
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics.schema import ConfigError

pytest.importorskip("ray")
pytest.importorskip("optuna")

#: A few seconds of training per trial: 2 rollouts of 4 copies x 64 steps, no warm start.
TINY = [
    "training.imitation_flights=0",
    "ppo.n_envs=4", "ppo.n_steps=64", "ppo.batch_size=64", "ppo.n_epochs=1",
    "ppo.n_timesteps=512", "ppo.net_arch=[8]", "training.checkpoint_every_steps=256",
    "training.eval_every_steps=0", "training.reference_start_fraction=0.0",
]


def _command(*args: str) -> list[str]:
    sets = [item for override in TINY for item in ("--set", override)]
    return [sys.executable, "-m", "ascentgym.cli.main", *args, *sets]


def test_grid_values_are_read_as_toml_and_expanded_with_every_seed():
    grid = parse_grid(["ppo.n_epochs=5,10", "env.pitch_reference=horizontal,air_velocity"])
    assert grid == {"ppo.n_epochs": [5, 10], "env.pitch_reference": ["horizontal", "air_velocity"]}
    trials = expand([0, 1], grid)
    assert len(trials) == 8
    assert trials[1] == Trial(1, 1, {"ppo.n_epochs": 5, "env.pitch_reference": "horizontal"})
    assert trials[-1].overrides == ['ppo.n_epochs=10', 'env.pitch_reference="air_velocity"']
    assert toml_literal(3e-4) == "0.0003"
    with pytest.raises(ConfigError, match=r"ppo\.n_epochs=.*key\.sub=value1"):
        parse_grid(["ppo.n_epochs="])


def test_search_dimensions_are_checked_by_the_schema(tmp_path):
    base = load_experiment()
    cases = {
        'key = "ppo.no_such_key"\nlow = 1.0\nhigh = 2.0': "has no key 'no_such_key'",
        'key = "env.control_step_s"\nlow = 1.0\nhigh = 2.0': "must be a key of one of",
        'key = "ppo.learning_rate"\nlow = 2.0\nhigh = 1.0': "low < high",
        'key = "ppo.learning_rate"\nlow = 0.0\nhigh = 1.0\nlog = true': "log range",
        'key = "ppo.n_epochs"': "either low and high, or choices",
    }
    for body, reason in cases.items():
        path = tmp_path / "search.toml"
        path.write_text(f'name = "s"\nvehicle = "vehicles/imaging_3stage.toml"\n'
                        f'mission = "missions/imaging_500km_40deg.toml"\n[[search]]\n{body}\n')
        with pytest.raises(ConfigError, match=f"{path}: search\\[0\\].*{reason}"):
            load_experiment(path)
    assert base.search == ()


def test_the_objective_is_the_success_rate_discounted_by_the_gap():
    hit = {"success": True, "dv_gap_mps": 100.0}
    miss = {"success": False, "dv_gap_mps": -500.0}  # a miss's gap does not count
    assert objective([hit, hit, miss, miss]) == pytest.approx(0.5 * 0.9)
    assert objective([miss]) == 0.0
    assert objective([{"success": True, "dv_gap_mps": 5000.0}]) == 0.0


def _run_folders(folder: Path) -> list[Path]:
    """The finished trials' run folders of a sweep folder, or of every sweep under it."""
    pattern = "trials/*/*/*/metrics.json"
    found = [*folder.glob(pattern), *folder.glob(f"*/{pattern}")]
    return sorted(p.parent for p in found)


@pytest.mark.slow
def test_a_killed_two_seed_sweep_resumes_to_two_complete_runs(tmp_path):
    runs = tmp_path / "sweeps"
    # The kill must fall while the second trial trains: in a warm Ray worker a trial of
    # 512 steps took 0.36 s, less than the poll (CI, 2026-12-22), so the trials here
    # train 8192 steps and the poll is 50 ms.
    longer = ("--set", "ppo.n_timesteps=8192")
    killed = subprocess.Popen(
        _command("sweep", "--seeds", "0", "1", "--workers", "1", "--runs", str(runs), *longer),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )
    deadline = time.monotonic() + 600
    while not _run_folders(runs) and time.monotonic() < deadline and killed.poll() is None:
        time.sleep(0.05)
    os.killpg(killed.pid, signal.SIGKILL)  # the driver and its Ray workers
    killed.wait()
    first = _run_folders(runs)
    assert len(first) == 1, "the first trial should have finished before the kill"
    kept = (first[0] / "metrics.json").read_text()
    sweep = next(runs.iterdir())
    resumed = subprocess.run(
        [sys.executable, "-m", "ascentgym.cli.main", "sweep", "--resume", str(sweep),
         "--workers", "2", "--json"],
        capture_output=True, text=True, timeout=900,
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    summary = json.loads(resumed.stdout)
    assert [row["seed"] for row in summary["trials"]] == [0, 1]
    assert len(_run_folders(sweep)) == 2
    assert (first[0] / "metrics.json").read_text() == kept  # the finished trial was kept
    assert (sweep / "summary.png").stat().st_size > 0
    assert len((sweep / "summary.csv").read_text().splitlines()) == 3
    compare = subprocess.run(
        [sys.executable, "-m", "ascentgym.cli.main", "compare", str(sweep), "--json"],
        capture_output=True, text=True, timeout=120, check=True,
    )
    assert len(json.loads(compare.stdout)["runs"]) == 2


@pytest.mark.slow
def test_a_tune_of_three_trials_writes_an_experiment_that_train_takes(tmp_path):
    experiment = tmp_path / "search.toml"
    experiment.write_text(
        'name = "search"\nvehicle = "vehicles/imaging_3stage.toml"\n'
        'mission = "missions/imaging_500km_40deg.toml"\n'
        '[[search]]\nkey = "ppo.learning_rate"\nlow = 1e-4\nhigh = 1e-3\nlog = true\n'
        '[[search]]\nkey = "ppo.n_epochs"\nchoices = [1, 2]\n'
    )
    runs = tmp_path / "tune"
    result = subprocess.run(
        _command("tune", str(experiment), "--trials", "3", "--episodes", "2",
                 "--checkpoints", "1", "--workers", "2", "--runs", str(runs), "--json"),
        capture_output=True, text=True, timeout=900,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    best = json.loads(result.stdout)
    spec = load_experiment(best["experiment"])
    assert spec.ppo.learning_rate == best["values"]["ppo.learning_rate"]
    assert spec.ppo.n_epochs == best["values"]["ppo.n_epochs"]
    assert spec.ppo.n_timesteps == 512  # the base's own settings are kept
    assert len(spec.search) == 2
    assert len(list(runs.glob("*/trials/*/*/*/metrics.json"))) == 3
    assert tomllib.loads(Path(best["experiment"]).read_text())["name"] == "search"
