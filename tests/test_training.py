"""PPO training runs: the config schema, the run folder, resume after a kill, determinism,
and the evaluation harness's figures for the optimum itself."""

from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ascentgym.agents.best_model import is_better
from ascentgym.agents.evaluate import evaluate_law, reference_optimum
from ascentgym.agents.run_folder import (
    BEST,
    CHECKPOINT,
    EVALUATIONS_FILE,
    read_curve,
    read_evaluations,
)
from ascentgym.agents.train import train
from ascentgym.envs.config import load_experiment
from ascentgym.envs.physics.constants import G0
from ascentgym.envs.physics.schema import ConfigError
from stable_baselines3 import PPO

#: A run small enough for the test suite: 4 copies, 32-step rollouts, 512 steps.
TINY = (
    "training.imitation_flights=0",
    "ppo.n_envs=4",
    "ppo.n_steps=32",
    "ppo.batch_size=64",
    "ppo.n_epochs=2",
    "ppo.n_timesteps=512",
    "training.checkpoint_every_steps=128",
    "training.eval_every_steps=256",
)


def _tiny(*extra: str):
    return load_experiment(None, (*TINY, *extra))


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return train(_tiny(), root, TINY, progress_bar=False)


# ---------------------------------------------------------------------------- schema


def test_ppo_section_rejects_unknown_keys_wrong_types_and_impossible_values(tmp_path):
    with pytest.raises(ConfigError, match=r"--set ppo.n_step=8: ppo.n_step: unknown key"):
        load_experiment(None, ["ppo.n_step=8"])
    with pytest.raises(ConfigError, match=r"ppo.gamma: expected a number, got a string"):
        load_experiment(None, ["ppo.gamma=high"])
    with pytest.raises(ConfigError, match=r"ppo.batch_size: must divide n_envs \* n_steps"):
        load_experiment(None, ["ppo.batch_size=1000"])
    with pytest.raises(ConfigError, match=r"curriculum_start_scale: must be at least 1.0, got 0.5"):
        load_experiment(None, ["training.curriculum_start_scale=0.5"])
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'name = "bad"\nvehicle = "vehicles/imaging_3stage.toml"\n'
        'mission = "missions/imaging_500km_40deg.toml"\n[ppo]\nlearning_rate = -1.0\n'
    )
    with pytest.raises(ConfigError, match=rf"{bad}: ppo.learning_rate: must be greater than 0.0"):
        load_experiment(bad)


# ---------------------------------------------------------------------------- run folder


def test_a_short_run_leaves_a_complete_run_folder(tiny_run):
    run_dir, metrics = tiny_run
    spec = _tiny()
    assert run_dir.parent.name == spec.name
    assert run_dir.name.startswith(f"{spec.seed}-")
    for name in (
        "config.json",
        "provenance.json",
        "model.zip",
        "vecnormalize.pkl",
        "learning_curve.csv",
        "metrics.json",
        f"{CHECKPOINT}/model.zip",
        f"{CHECKPOINT}/vecnormalize.pkl",
        f"{CHECKPOINT}/state.json",
    ):
        assert (run_dir / name).is_file(), name
    assert any((run_dir / "tensorboard").rglob("events.out.tfevents.*"))
    provenance = json.loads((run_dir / "provenance.json").read_text())
    assert provenance["overrides"] == list(TINY)
    assert {"git_commit", "versions", "command"} <= set(provenance)
    assert "stable-baselines3" in provenance["versions"]
    saved = json.loads((run_dir / "metrics.json").read_text())
    assert saved == json.loads(json.dumps(metrics))
    assert saved["training"]["timesteps"] == 512
    assert saved["training"]["env_steps_per_s"] > 0
    nominal = saved["nominal"]
    assert {"final_mass_kg", "dv_gap_mps", "perigee_altitude_km", "success"} <= set(nominal)
    curve = read_curve(run_dir)
    assert [row["timesteps"] for row in curve] == [128.0 * k for k in range(1, 5)]
    # Nominal evaluations every 256 steps and of the final model; a 512-step policy does
    # not reach the orbit, so there is no best model.
    with (run_dir / EVALUATIONS_FILE).open() as handle:
        evaluations = list(csv.DictReader(handle))
    assert [int(row["timesteps"]) for row in evaluations] == [256, 512]
    assert float(evaluations[-1]["final_mass_kg"]) == pytest.approx(nominal["final_mass_kg"])
    assert not (run_dir / BEST).exists() and "best" not in saved
    rows = read_evaluations(run_dir)  # what the report's learning-curve panel reads
    assert [row["timesteps"] for row in rows] == [256.0, 512.0]
    assert [row["success"] for row in rows] == [False, False]
    assert rows[-1]["final_mass_kg"] == pytest.approx(nominal["final_mass_kg"])


def test_a_best_model_must_reach_the_orbit_and_keep_more_mass():
    orbit = {"success": True, "final_mass_kg": 450.0}
    assert is_better(orbit, None)
    assert not is_better({"success": False, "final_mass_kg": 470.0}, None)
    assert is_better({"success": True, "final_mass_kg": 451.0}, orbit)
    assert not is_better({"success": True, "final_mass_kg": 449.0}, orbit)


def _policy_weights(run_dir: Path) -> list[np.ndarray]:
    from stable_baselines3 import PPO

    model = PPO.load(run_dir / "model.zip", device="cpu")
    return [t.detach().numpy() for t in model.policy.state_dict().values()]


def test_same_config_and_seed_give_the_same_metrics(tiny_run, tmp_path):
    run_dir, metrics = tiny_run
    again_dir, again = train(_tiny(), tmp_path, TINY, progress_bar=False)
    assert again["nominal"] == metrics["nominal"]
    np.testing.assert_equal(read_curve(again_dir), read_curve(run_dir))  # NaN == NaN here
    for ours, theirs in zip(_policy_weights(again_dir), _policy_weights(run_dir), strict=True):
        np.testing.assert_array_equal(ours, theirs)
    other_dir, _ = train(_tiny("seed=1"), tmp_path, progress_bar=False)
    differ = [
        not np.array_equal(ours, theirs)
        for ours, theirs in zip(_policy_weights(other_dir), _policy_weights(run_dir), strict=True)
    ]
    assert any(differ), "another seed should train other weights"


def test_a_killed_run_resumes_from_its_last_checkpoint(tmp_path):
    """SIGKILL a training process once it has written a checkpoint, then resume it: the run
    trains to its full length and its learning curve has no step twice."""
    overrides = (*TINY[:-3], "ppo.n_timesteps=6000", "training.checkpoint_every_steps=256")
    command = [sys.executable, "-m", "ascentgym.cli.main", "train", "--no-progress",
               "--runs", str(tmp_path)]
    for text in overrides:
        command += ["--set", text]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120.0
    state = None
    while time.monotonic() < deadline and process.poll() is None:
        found = list(tmp_path.glob(f"*/*/{CHECKPOINT}/state.json"))
        if found:
            state = found[0]
            break
        time.sleep(0.2)
    assert state is not None, process.stderr.read().decode() if process.poll() else "no checkpoint"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    run_dir = state.parent.parent
    assert not (run_dir / "metrics.json").exists(), "the run should not have finished"
    killed_at = json.loads(state.read_text())["num_timesteps"]
    assert 0 < killed_at < 6000
    _, metrics = train(None, resume=run_dir, progress_bar=False)
    assert json.loads(state.read_text())["num_timesteps"] >= 6000
    assert metrics["training"]["resumed"] is False  # no metrics existed before the resume
    steps = [row["timesteps"] for row in read_curve(run_dir)]
    assert steps == sorted(set(steps)) and steps[-1] >= 6000


# ---------------------------------------------------------------------------- evaluation


def test_the_optimum_evaluated_against_itself_has_no_delta_v_gap():
    """The harness flies the optimum's open-loop replay: its gap must be zero within issue
    3's replay bound on mass (0.5 %), i.e. |gap| <= g0 Isp ln(1/0.995)."""
    spec = load_experiment()
    reference = reference_optimum(spec)
    figures = evaluate_law(reference.open_loop, spec, reference).figures
    bound = G0 * reference.last_isp_s * math.log(1.0 / 0.995)
    assert abs(figures["dv_gap_mps"]) <= bound
    assert figures["success"]
    assert figures["final_mass_kg"] == pytest.approx(reference.final_mass_kg, rel=5e-3)
    # The gap is the documented formula of the two masses.
    ratio = reference.final_mass_kg / figures["final_mass_kg"]
    expected = G0 * reference.last_isp_s * np.log(ratio)
    assert figures["dv_gap_mps"] == pytest.approx(expected, rel=1e-12)


# ---------------------------------------------------------------------------- command line


def test_evaluate_writes_the_json_and_report_md(tiny_run, capsys):
    from ascentgym.cli.main import main

    run_dir, _ = tiny_run
    code = main(["evaluate", str(run_dir), "--laws", "ppo", "optimal_open_loop", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    keys = {"final_mass_kg", "dv_gap_mps", "perigee_altitude_km", "apogee_altitude_km",
            "inclination_deg", "success"}
    assert set(summary["laws"]) == {"ppo", "optimal_open_loop"}
    for figures in summary["laws"].values():
        assert keys <= set(figures)
    assert summary["laws"]["optimal_open_loop"]["success"]
    report = (run_dir / "report.md").read_text()
    assert "| ppo |" in report and "| optimal_open_loop |" in report
    for picture in ("trajectories.png", "learning_curve.png"):
        assert (run_dir / picture).is_file() and f"]({picture})" in report


def test_evaluate_rejects_unknown_laws_and_missing_runs(tiny_run, tmp_path, capsys):
    from ascentgym.cli.main import main

    run_dir, _ = tiny_run
    for argv, message in (
        (["evaluate", str(run_dir), "--laws", "no_such_law"], "unknown laws"),
        (["evaluate", "--pretrained", "no_such_policy"], "no pretrained policy"),
        (["evaluate", str(run_dir), "--model", "best"], r"no model\.zip in .*best"),
    ):  # bad input: exit status 2 and one line (the tiny run has no best/)
        assert main(argv) == 2
        assert re.search(message, capsys.readouterr().err)


def test_compare_puts_runs_side_by_side(tiny_run, tmp_path, capsys):
    from ascentgym.cli.main import main

    run_dir, metrics = tiny_run
    assert main(["compare", str(run_dir), str(run_dir), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["runs"]
    assert len(rows) == 2
    assert rows[0]["final_mass_kg"] == metrics["nominal"]["final_mass_kg"]
    assert rows[0]["seed"] == 0 and rows[0]["timesteps"] == 512
    assert rows[0]["best_final_mass_kg"] is None  # no flight of a 512-step policy got there
    assert main(["compare", str(tmp_path)]) == 2
    assert "no metrics.json" in capsys.readouterr().err


def test_linear_learning_rate_falls_to_zero_over_the_run():
    """ppo.learning_rate_schedule = "linear": rl-zoo3's lin_<rate>, rate x progress left."""
    from ascentgym.agents.train import learning_rate

    schedule = learning_rate(3e-4, "linear")
    assert [schedule(p) for p in (1.0, 0.5, 0.0)] == pytest.approx([3e-4, 1.5e-4, 0.0])
    assert learning_rate(3e-4, "constant") == 3e-4
    with pytest.raises(ConfigError, match="learning_rate_schedule"):
        load_experiment(None, ['ppo.learning_rate_schedule="cosine"'])


def test_the_update_past_the_last_step_runs_at_rate_zero_not_below(tmp_path):
    """SB3 trains on the rollout that passes ``n_timesteps`` with progress remaining < 0: a
    run of 1.5 rollouts takes its second update at rate 0, so the linear rate never turns
    negative (which undid the policies trained before this was fixed)."""
    overrides = ("ppo.n_timesteps=192", 'ppo.learning_rate_schedule="linear"')
    run_dir, _ = train(_tiny(*overrides), tmp_path, overrides, progress_bar=False)
    model = PPO.load(run_dir / "model.zip", device="cpu")
    assert model.num_timesteps == 256  # two rollouts of 4 x 32 steps
    assert [g["lr"] for g in model.policy.optimizer.param_groups] == [0.0]


def test_gsde_settings_reach_the_ppo_model(tmp_path):
    """ppo.use_sde / ppo.sde_sample_freq: rl-zoo3's names, passed on to SB3's PPO."""
    from ascentgym.agents.train import make_model, make_training_env

    spec = _tiny("ppo.use_sde=true", "ppo.sde_sample_freq=8")
    env = make_training_env(spec)
    model = make_model(spec, env, tmp_path)
    assert model.use_sde and model.sde_sample_freq == 8
    assert not make_model(_tiny(), env, tmp_path).use_sde
    with pytest.raises(ConfigError, match="sde_sample_freq: must be at least -1"):
        load_experiment(None, ["ppo.sde_sample_freq=-2"])


def test_training_faults_reach_the_training_copies_and_the_selection_flights_only():
    """training.faults: the copies PPO trains on draw the [faults] table's faults, and so
    do the selection's dispersed flights; the experiment's own env stays unfaulted."""
    from ascentgym.agents.best_model import BestModelCallback
    from ascentgym.agents.train import make_training_env

    pad = ("ppo.n_envs=16", "training.reference_start_fraction=0")  # (those fly no fault)
    spec = _tiny(*pad, "training.faults=true", "training.eval_episodes=16")
    assert not spec.faults.enabled
    faulted = make_training_env(spec)
    faulted.reset()
    # The default [faults] probabilities sum to 1, and each kind can strike this vehicle.
    assert all(f is not None for f in faulted.unwrapped.vector_env.task.faults)
    selection = BestModelCallback(spec, Path("unused"), every_steps=1)._dispersed_env()
    selection.reset(seed=0)
    assert all(f is not None for f in selection.task.faults)
    unfaulted = make_training_env(_tiny(*pad))
    unfaulted.reset()
    assert all(f is None for f in unfaulted.unwrapped.vector_env.task.faults)


def _ended(
    cut_off: bool, crashed: bool, violated: bool, widened: bool = False, start_s: float = 0.0
) -> dict:
    """A finished episode's info, as the adapter passes it to the callbacks."""
    return {
        "start_time_s": start_s,
        "is_success": cut_off and not violated,
        "is_success_widened": widened,
        "final_mass_kg": 400.0,
        "cut_off": cut_off,
        "crashed": crashed,
        "envelope_violated": violated,
    }


def _rollout(callback, infos: list[dict]):
    """Feed ``callback`` one rollout whose last step ends the episodes with an info."""
    from types import SimpleNamespace

    from stable_baselines3.common.logger import configure

    callback.model = SimpleNamespace(ep_info_buffer=[{"r": 1.0}], logger=configure(None, []))
    callback.num_timesteps += 128
    callback.update_locals({"infos": infos, "dones": [bool(info) for info in infos]})
    callback._on_step()
    callback._on_rollout_end()
    return callback


def test_learning_curve_counts_how_the_episodes_ended(tmp_path):
    from ascentgym.agents.train import RunCallback

    _rollout(
        RunCallback(_tiny(), tmp_path),
        [
            _ended(True, False, False),
            _ended(True, False, True),
            _ended(False, True, True),
            _ended(True, False, False, start_s=120.0),  # a reference start
            {},
        ],
    )
    (row,) = read_curve(tmp_path)
    assert row["episodes"] == 4
    assert row["launch_start_episodes"] == 3
    assert row["launch_start_success_rate"] == pytest.approx(1 / 3)
    assert row["success_rate"] == pytest.approx(2 / 4)
    assert row["cutoff_rate"] == pytest.approx(3 / 4)
    assert row["crash_rate"] == pytest.approx(1 / 4)
    assert row["envelope_violation_rate"] == pytest.approx(2 / 4)


def test_a_curve_from_an_older_run_keeps_its_columns_on_resume(tmp_path):
    from ascentgym.agents.run_folder import CURVE_FILE, append_curve

    old = "timesteps,episodes,mean_return,success_rate,mean_final_mass_kg\n128,2,1.0,0.5,400.0\n"
    (tmp_path / CURVE_FILE).write_text(old)
    append_curve(
        tmp_path,
        {
            "timesteps": 256,
            "episodes": 1,
            "mean_return": 2.0,
            "success_rate": 1.0,
            "mean_final_mass_kg": 410.0,
            "crash_rate": 0.0,
        },
    )
    assert [row["timesteps"] for row in read_curve(tmp_path)] == [128.0, 256.0]
    assert read_curve(tmp_path)[1] == {
        "timesteps": 256.0,
        "episodes": 1.0,
        "mean_return": 2.0,
        "success_rate": 1.0,
        "mean_final_mass_kg": 410.0,
    }


def test_success_curriculum_tightens_only_after_rollouts_that_reach_the_widened_orbit(tmp_path):
    from ascentgym.agents.train import RunCallback

    spec = _tiny(
        'training.curriculum="success"',
        "training.curriculum_start_scale=1.2",
        "training.curriculum_success_rate=0.5",
        "training.curriculum_shrink=0.9",
    )
    callback = RunCallback(spec, tmp_path)
    hit, miss = _ended(True, False, False, widened=True), _ended(True, False, False)
    _rollout(callback, [hit, miss, miss])  # 1/3 < 0.5: no change
    assert callback.scale == pytest.approx(1.2)
    _rollout(callback, [hit, miss])  # 1/2: shrinks
    assert callback.scale == pytest.approx(1.08)
    _rollout(callback, [{}])  # no finished episode: no change
    assert callback.scale == pytest.approx(1.08)
    _rollout(callback, [hit])  # never below the mission's own tolerances
    assert callback.scale == 1.0
    scales = [row["tolerance_scale"] for row in read_curve(tmp_path)]
    assert scales == pytest.approx([1.2, 1.2, 1.08, 1.08])


def test_a_resumed_run_continues_from_its_saved_curriculum_scale(tmp_path):
    """The checkpoint holds the curriculum's scale; a resumed success-curriculum run
    starts from it (a tiny run finishes no episode, so the scale stays where it was)."""
    spec = _tiny('training.curriculum="success"', "training.curriculum_start_scale=4.0")
    run_dir, _ = train(spec, runs_root=tmp_path, progress_bar=False)
    state_file = run_dir / CHECKPOINT / "state.json"
    state = json.loads(state_file.read_text())
    assert state["tolerance_scale"] == 4.0
    state_file.write_text(json.dumps({**state, "tolerance_scale": 2.5}))
    train(spec, resume=run_dir, progress_bar=False, extend_to=640)
    curve = read_curve(run_dir)
    assert [row["tolerance_scale"] for row in curve] == [4.0, 4.0, 4.0, 4.0, 2.5]
    assert json.loads(state_file.read_text())["tolerance_scale"] == 2.5


def test_pooled_success_rate_weights_rollouts_by_their_episodes():
    from ascentgym.agents.report import POOLED_ROLLOUTS, pooled_rate

    curve = [{"rate": 1.0, "n": 1}, {"rate": 0.0, "n": 3}, {"rate": math.nan, "n": 0}]
    assert pooled_rate(curve, "rate", "n") == [1.0, 0.25, 0.25]
    assert math.isnan(pooled_rate([{"rate": math.nan, "n": 0}], "rate", "n")[0])
    # The window: once POOLED_ROLLOUTS later rollouts are in, the first drops out.
    later = [{"rate": 0.5, "n": 2}] * POOLED_ROLLOUTS
    assert pooled_rate([{"rate": 1.0, "n": 2}, *later], "rate", "n")[-1] == 0.5
