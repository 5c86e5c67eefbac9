"""The imitation warm start, computed once per experiment and seed and kept on disk.

The warm start (:func:`.imitation.warm_start`: demonstrations, behaviour cloning and the
DAgger rounds) takes 22.5 of a default run's 28.3 minutes from scratch, and a change to the PPO
phase alone (its rate, clip range, steps, reference starts, model selection) leaves it as
it was. It is kept in ``~/.cache/ascentgym/warm_starts/<key>.npz``: the fitted actor
parameters, the frozen observation statistics and the figures of ``imitation.json``. The
key hashes the resolved experiment less the keys in :data:`PPO_PHASE_KEYS`, which act only
after the warm start, so a cache hit gives the run the model a computed warm start gives
(the warm start draws from no global random state, ``tests/test_warm_start_cache.py``).
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from ascentgym.agents import imitation
from ascentgym.agents.own_optimum import cache_folder, save_npz
from ascentgym.envs.config import ExperimentSpec
from ascentgym.envs.physics.schema import to_dict
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

#: Part of the key: raised whenever the warm start changes for the same experiment.
CACHE_VERSION = 1
#: Keys that act only after the warm start, and so are not part of the cache key.
PPO_PHASE_KEYS: dict[str, tuple[str, ...]] = {
    "": ("name", "description", "search"),
    "ppo": (
        "n_timesteps", "normalize_reward", "n_steps", "batch_size", "n_epochs", "gamma",
        "gae_lambda", "learning_rate", "learning_rate_schedule", "clip_range", "ent_coef",
        "vf_coef", "max_grad_norm", "target_kl", "log_std_init",
    ),
    "training": (
        "checkpoint_every_steps", "eval_every_steps", "eval_episodes", "curriculum_start_scale",
        "curriculum_fraction", "curriculum", "curriculum_success_rate", "curriculum_shrink",
        "reference_start_fraction", "reference_start_max_s", "reference_start_anneal_fraction",
        "imitation_critic_steps", "faults",
    ),
}
#: The actor's fitted parameters (the noise ``log_std`` is ``ppo.log_std_init``'s).
FITTED_PREFIXES = ("mlp_extractor.policy_net.", "action_net.")


def warm_start_key(spec: ExperimentSpec) -> str:
    """A hash of what decides the warm start: ``spec`` less :data:`PPO_PHASE_KEYS`, and
    the two cache versions (this module's and the demonstrations')."""
    table = to_dict(spec)
    for section, keys in PPO_PHASE_KEYS.items():
        part = table[section] if section else table
        for key in keys:
            part.pop(key, None)
    text = json.dumps([table, CACHE_VERSION, imitation.CACHE_VERSION], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cached_warm_start(
    spec: ExperimentSpec, model: PPO, env: Any, progress: bool = True, folder: Path | None = None
) -> dict[str, Any]:
    """Warm-start ``model`` and ``env``'s normaliser as :func:`.imitation.warm_start` does,
    from ``folder`` (default ``~/.cache/ascentgym/warm_starts``) when this experiment and
    seed were warm-started before; returns its figures, with ``cached`` and
    ``wall_time_s`` this call's own wall time (s; ``computed_wall_time_s``: the first's)."""
    started = time.perf_counter()
    path = (folder or cache_folder().parent / "warm_starts") / f"{warm_start_key(spec)}.npz"
    if path.is_file():
        with np.load(path) as stored:
            names = [k for k in stored.files if k.startswith(FITTED_PREFIXES)]
            fitted = {k: torch.as_tensor(stored[k]) for k in names}
            model.policy.load_state_dict(fitted, strict=False)
            if isinstance(env, VecNormalize):
                imitation.freeze_normalizer(
                    env, stored["obs_mean"], stored["obs_var"], float(stored["obs_count"])
                )
            figures = json.loads(str(stored["figures"]))
        return {**figures, "cached": True, "wall_time_s": time.perf_counter() - started}
    figures = imitation.warm_start(spec, model, env, progress)
    fitted = {
        k: v.detach().numpy()
        for k, v in model.policy.state_dict().items()
        if k.startswith(FITTED_PREFIXES)
    }
    statistics = {}
    if isinstance(env, VecNormalize):
        statistics = {
            "obs_mean": env.obs_rms.mean, "obs_var": env.obs_rms.var,
            "obs_count": env.obs_rms.count,
        }
    record = {**figures, "computed_wall_time_s": figures["wall_time_s"]}
    save_npz(path, figures=json.dumps(record), **fitted, **statistics)
    return {**record, "cached": False}
