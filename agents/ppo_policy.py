"""A trained PPO model (with its ``VecNormalize`` statistics) as a guidance policy."""

from __future__ import annotations

import copy
import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

if TYPE_CHECKING:
    from ascentgym.envs.task import AscentTask


@dataclass
class PPOGuidance:
    """Flies a run's model deterministically (the mean action, in float64) through
    :func:`~ascentgym.baselines.guidance.policy.fly`, normalising observations with the run's own
    ``VecNormalize`` statistics, as in training. A model trained on a frame stack
    (``ppo.frame_stack``) gets the last frames, as SB3's ``VecFrameStack`` gave them: the
    oldest first, zeros before the episode's first observation. One flight or a batch."""

    model: PPO
    normalizer: VecNormalize | None = None
    name: str = "ppo"
    #: False: SB3's own float32 ``predict``, as PPO's rollouts act (the DAgger student).
    float64: bool = True
    _frames: np.ndarray | None = field(default=None, repr=False)
    _actor: torch.nn.Module | None = field(default=None, repr=False)

    @classmethod
    def load(cls, folder: Path, model_file: str = "model.zip") -> PPOGuidance:
        """Load ``model.zip`` and, if present, ``vecnormalize.pkl`` from ``folder``."""
        model = PPO.load(folder / model_file, device="cpu")
        stats = folder / "vecnormalize.pkl"
        if not stats.exists():
            return cls(model)
        with stats.open("rb") as handle:
            normalizer = pickle.load(handle)  # VecNormalize pickles without its env
        normalizer.training = False
        return cls(model, normalizer)

    def reset(self, task: AscentTask) -> None:
        """A new episode: the frame stack (if any) starts empty."""
        self._frames = None

    def action(self, observation: np.ndarray, task: AscentTask) -> np.ndarray:
        observation = self.stacked(observation)
        if self.normalizer is not None:
            observation = self.normalizer.normalize_obs(observation)
        if not self.float64:
            action, _ = self.model.predict(observation, deterministic=True)
            return np.asarray(action, dtype=np.float32)
        return self.mean_action(observation).astype(np.float32)

    def mean_action(self, observation: np.ndarray) -> np.ndarray:
        """The actor's mean for normalised ``observation`` (one or a batch), clipped to the
        action space, as SB3's deterministic ``predict`` gives it but evaluated in float64:
        in float32 torch rounds a row differently alone and in a batch, and a flight's
        orbit error amplifies that 5e-7 in the action ~50 times. The actor is copied at the
        first call: a law made before the model trains on flies the model as it was then."""
        if self._actor is None:
            policy = self.model.policy
            layers = torch.nn.Sequential(policy.mlp_extractor.policy_net, policy.action_net)
            self._actor = copy.deepcopy(layers).double().eval()
        with torch.no_grad():
            mean = self._actor(torch.as_tensor(np.asarray(observation, dtype=np.float64)))
        space = self.model.action_space
        return np.clip(mean.numpy(), space.low, space.high)

    def stacked(self, observation: np.ndarray) -> np.ndarray:
        """``observation`` behind the frames before it, as wide as the model's input."""
        width, size = self.model.observation_space.shape[-1], observation.shape[-1]
        if width == size:
            return observation
        if self._frames is None:
            self._frames = np.zeros((*observation.shape[:-1], width), dtype=np.float32)
        self._frames = np.concatenate((self._frames[..., size:], observation), axis=-1)
        return self._frames
