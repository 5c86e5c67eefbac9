"""The imitation warm start is kept per experiment and seed: a second run of the same
experiment, or one that differs only in its PPO phase, takes it from the cache and
trains to the model a computed warm start gives."""

from __future__ import annotations

import json
import pickle

import numpy as np
import pytest
import torch
from ascentgym.agents import imitation
from ascentgym.agents.train import train
from ascentgym.agents.warm_start_cache import warm_start_key
from ascentgym.envs.config import load_experiment
from stable_baselines3 import PPO
from test_imitation import TINY

#: One DAgger round of one flight, so the expert's solves are inside the warm start.
DAGGER = (*TINY, "training.imitation_dagger_rounds=1", "training.imitation_dagger_flights=1")


def test_the_key_leaves_out_only_what_acts_after_the_warm_start():
    key = warm_start_key(load_experiment(None, DAGGER))
    for ppo_phase in ("ppo.learning_rate=3e-5", "ppo.log_std_init=-3",
                      "training.reference_start_max_s=300", "training.eval_every_steps=500",
                      "training.imitation_critic_steps=7", "training.faults=true", "name=other"):
        assert warm_start_key(load_experiment(None, (*DAGGER, ppo_phase))) == key, ppo_phase
    for warm in ("seed=1", "training.imitation_epochs=41", "ppo.net_arch=[32, 32]",
                 "training.imitation_dagger_flights=2", "dispersions.thrust_sigma=0.02",
                 "env.observe_thrust_acceleration=false"):
        assert warm_start_key(load_experiment(None, (*DAGGER, warm))) != key, warm


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_a_second_run_takes_the_warm_start_from_the_cache_and_trains_to_the_same_model(
    tmp_path, monkeypatch
):
    """The second run does not warm-start again (a computed warm start would raise), and its
    final model, PPO steps included, is the first's to the bit: so the warm start also
    draws from no global random state that PPO's sampling uses."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    spec = load_experiment(None, DAGGER)
    first, first_metrics = train(spec, tmp_path / "a", DAGGER, progress_bar=False)

    def computed(*_args, **_kwargs):
        raise AssertionError("the warm start was computed again")

    monkeypatch.setattr(imitation, "warm_start", computed)
    second, second_metrics = train(spec, tmp_path / "b", DAGGER, progress_bar=False)
    records = [json.loads((run / imitation.FIGURES_FILE).read_text()) for run in (first, second)]
    assert [r["cached"] for r in records] == [False, True]
    assert records[1]["computed_wall_time_s"] == records[0]["wall_time_s"]
    assert records[1]["pairs"] == records[0]["pairs"] and records[0]["dagger_pairs"] > 0
    a, b = (PPO.load(r / "model.zip", device="cpu").policy.state_dict() for r in (first, second))
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert first_metrics["nominal"] == second_metrics["nominal"]
    statistics = []
    for run in (first, second):
        with open(run / "vecnormalize.pkl", "rb") as stored:
            normalizer = pickle.load(stored)
        statistics.append((normalizer.obs_rms.mean, normalizer.obs_rms.var, normalizer.training))
    np.testing.assert_array_equal(statistics[0][0], statistics[1][0])
    np.testing.assert_array_equal(statistics[0][1], statistics[1][1])
    assert statistics[0][2] is statistics[1][2] is False  # frozen on the demonstrations'
