"""A run killed (SIGKILL) at a checkpoint and resumed ends as the uninterrupted run does,
bit for bit: weights, normalisation statistics, learning curve, evaluations, best model
and metrics (all but the wall-clock figures). With dispersions, reference starts, the
tolerance curriculum and an evaluation due at the very step of the checkpoint."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import torch
from ascentgym.agents.run_folder import (
    BEST,
    CHECKPOINT,
    CURVE_FILE,
    EVALUATIONS_FILE,
    MODEL_FILE,
    NORMALIZE_FILE,
)
from ascentgym.agents.train import FinishedRunError, train
from ascentgym.envs.config import load_experiment

#: 4 copies, 128-step rollouts, 768 steps: checkpoints at every rollout start, evaluations
#: every 256 steps; the kill comes right after the second checkpoint (256 steps), before
#: the evaluation due there.
RUN = (
    "training.imitation_flights=0",
    "ppo.n_envs=4",
    "ppo.n_steps=32",
    "ppo.batch_size=64",
    "ppo.n_epochs=2",
    "ppo.n_timesteps=768",
    "training.checkpoint_every_steps=128",
    "training.eval_every_steps=256",
    "dispersions.enabled=true",
)
VARIANTS = {
    "default": (),
    "gSDE, reward normalisation, success curriculum": (
        "ppo.use_sde=true",
        "ppo.sde_sample_freq=8",
        "ppo.normalize_reward=true",
        'training.curriculum="success"',
    ),
}
KILL_AFTER_CHECKPOINTS = 2

_KILLED = """
import os, signal, sys
from pathlib import Path
import ascentgym.agents.train as training
from ascentgym.envs.config import load_experiment

overrides = sys.argv[2:]
saved = training.save_checkpoint
count = 0

def save_then_die(*args, **kwargs):
    global count
    folder = saved(*args, **kwargs)
    count += 1
    final = "resume" in kwargs and args[0].num_timesteps >= {total}
    if count == {kill} or (final and {kill} == 0):
        os.kill(os.getpid(), signal.SIGKILL)
    return folder

training.save_checkpoint = save_then_die
training.train(load_experiment(None, overrides), Path(sys.argv[1]), overrides, progress_bar=False)
"""


def _weights(run_dir: Path) -> dict[str, torch.Tensor]:
    from stable_baselines3 import PPO

    return PPO.load(run_dir / MODEL_FILE, device="cpu").policy.state_dict()


def _statistics(run_dir: Path) -> tuple[np.ndarray, ...]:
    import pickle

    with (run_dir / NORMALIZE_FILE).open("rb") as handle:
        normalizer = pickle.load(handle)
    return (normalizer.obs_rms.mean, normalizer.obs_rms.var, normalizer.ret_rms.var)


def _metrics(run_dir: Path) -> dict:
    metrics = json.loads((run_dir / "metrics.json").read_text())
    for key in ("wall_time_s", "env_steps_per_s", "resumed"):
        metrics["training"].pop(key)
    return metrics


def _whole_and_resumed(tmp_path: Path, overrides: tuple, kill: int, at: int) -> tuple[Path, Path]:
    """The uninterrupted run, and the same run SIGKILLed after checkpoint ``kill`` (0:
    after its final one), checked to have died at step ``at`` without its metrics, then
    resumed."""
    whole, _ = train(
        load_experiment(None, overrides), tmp_path / "whole", overrides, progress_bar=False
    )
    script = textwrap.dedent(_KILLED.format(kill=kill, total=768))
    process = subprocess.run(
        [sys.executable, "-c", script, str(tmp_path / "killed"), *overrides],
        capture_output=True,
        timeout=600,
    )
    assert process.returncode == -9, process.stderr.decode()
    (killed,) = (tmp_path / "killed").glob("*/*")
    state = json.loads((killed / CHECKPOINT / "state.json").read_text())
    assert state["num_timesteps"] == at and not (killed / "metrics.json").exists()
    train(None, resume=killed, progress_bar=False)
    return whole, killed


@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_a_run_killed_at_a_checkpoint_resumes_to_the_same_run(tmp_path, variant):
    overrides = (*RUN, *VARIANTS[variant])
    whole, killed = _whole_and_resumed(tmp_path, overrides, KILL_AFTER_CHECKPOINTS, 256)

    for name, tensor in _weights(whole).items():
        assert torch.equal(tensor, _weights(killed)[name]), name
    for a, b in zip(_statistics(whole), _statistics(killed), strict=True):
        assert np.array_equal(a, b)
    for table in (CURVE_FILE, EVALUATIONS_FILE):
        assert (killed / table).read_text() == (whole / table).read_text(), table
    evaluated = [line.split(",")[0] for line in (whole / EVALUATIONS_FILE).read_text().split()]
    assert evaluated[1:] == ["256", "512", "768"]  # the one due at the kill, and the final
    assert _metrics(killed) == _metrics(whole)
    best = whole / BEST / "figures.json"
    if best.exists():
        assert (killed / BEST / "figures.json").read_text() == best.read_text()
    training = json.loads((killed / "metrics.json").read_text())["training"]
    resumed_part_s = (768 - 256) / training["env_steps_per_s"]
    assert training["wall_time_s"] > resumed_part_s  # the part before the kill counts too
    # Resuming the finished run says so and changes nothing.
    before = {p: p.read_bytes() for p in killed.rglob("*") if p.is_file()}
    with pytest.raises(FinishedRunError, match="is finished"):
        train(None, resume=killed, progress_bar=False)
    assert before == {p: p.read_bytes() for p in killed.rglob("*") if p.is_file()}


def test_a_run_killed_after_its_final_checkpoint_resumes_to_the_same_run(tmp_path):
    """Killed between its last checkpoint (all 768 steps, the final evaluation written)
    and its metrics: the resume trains nothing, evaluates the final model again in place
    of the row it drops, and ends as the uninterrupted run does."""
    whole, killed = _whole_and_resumed(tmp_path, RUN, 0, 768)
    for name, tensor in _weights(whole).items():
        assert torch.equal(tensor, _weights(killed)[name]), name
    assert (killed / EVALUATIONS_FILE).read_text() == (whole / EVALUATIONS_FILE).read_text()
    assert _metrics(killed) == _metrics(whole)
