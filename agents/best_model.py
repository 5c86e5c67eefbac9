"""Periodic deterministic evaluation of a training run and its best model (rl-zoo3's
``EvalCallback`` with ``best_model``, judged the way ``ascentgym evaluate`` judges).

Every ``training.eval_every_steps`` the current policy flies the nominal mission
deterministically, with the live ``VecNormalize`` statistics, and, with
``training.eval_episodes`` = N > 0, N dispersed episodes from the pad in one batch, on the
selection's own seeds ``SELECTION_SEED + k``: apart from the training copies (``seed + i``)
and from ``ascentgym evaluate``'s episodes (``EVAL_SEED + k``), so the final evaluation
judges a policy on flights its selection never saw. Each evaluation is a row of
``evaluations.csv``. The best model (``best/``: model, statistics, ``figures.json``) is the
one inside the tolerances on the nominal flight that keeps the most mass there
(``eval_episodes = 0``) or that has the highest dispersed score (:func:`dispersed_score_kg`).

The evaluation envs are their own, so training draws the same random numbers with or
without them. A resumed run drops the rows after its checkpoint but keeps a ``best/``
saved after it: that model was flown and judged like any other.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from ascentgym.agents.ppo_policy import PPOGuidance
from ascentgym.agents.run_folder import (
    BEST,
    FIGURES_FILE,
    append_evaluation,
    best_figures,
    save_checkpoint,
)
from ascentgym.envs.config import ExperimentSpec
from ascentgym.envs.vector_env import AscentVectorEnv
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecNormalize

#: First seed of the model selection's dispersed episodes (training copies are seeded
#: ``seed + i``, ``ascentgym evaluate``'s episodes ``EVAL_SEED + k`` = 1,000,000 + k).
SELECTION_SEED = 2_000_000


def selection_seeds(episodes: int) -> list[int]:
    """The seeds of the selection's dispersed episodes."""
    return [SELECTION_SEED + k for k in range(episodes)]


def is_better(figures: dict[str, Any], best: dict[str, Any] | None) -> bool:
    """Inside the tolerances on the nominal flight, and a higher dispersed score than
    ``best`` (if any; without dispersed episodes, more nominal final mass)."""
    if not figures["success"]:
        return False
    if best is None:
        return True
    key = "dispersed_score_kg" if "dispersed_score_kg" in figures else "final_mass_kg"
    return key in best and figures[key] > best[key]


def dispersed_score_kg(episodes: list[dict[str, Any]], dry_mass_kg: float) -> float:
    """Mean final mass (kg) of the episodes, a flight outside the tolerances counted as if
    it had burned its last stage dry (``dry_mass_kg``): one number that rises with both the
    success rate and the mass kept (a miss in 64 episodes costs ~1.3 kg, ~8 m/s of Δv)."""
    return float(np.mean([e["final_mass_kg"] if e["success"] else dry_mass_kg for e in episodes]))


def fly_batch(env: AscentVectorEnv, policy: PPOGuidance, seeds: list[int]) -> list[dict[str, Any]]:
    """The first episode of each copy of ``env`` (copy ``k`` seeded ``seeds[k]``), flown by
    ``policy`` all at once; each episode's final info (SI units, radians)."""
    if env.autoreset_mode != AutoresetMode.SAME_STEP:
        raise ValueError("fly_batch needs an env in SAME_STEP autoreset mode")
    observation, _ = env.reset(seed=seeds)
    policy.reset(env.task)
    finals: list[dict[str, Any] | None] = [None] * env.num_envs
    while any(final is None for final in finals):
        action = policy.action(observation, env.task)
        observation, _, terminated, truncated, infos = env.step(action)
        for i in np.flatnonzero(terminated | truncated):
            if finals[i] is None:
                finals[i] = {
                    key: values[i]
                    for key, values in infos["final_info"].items()
                    if not key.startswith("_") and key != "elements"
                }
    return finals  # type: ignore[return-value]


class BestModelCallback(BaseCallback):
    """Evaluates the policy every ``every_steps`` (at rollout starts) and keeps the best."""

    def __init__(
        self, spec: ExperimentSpec, run_dir: Path, every_steps: int, last: int | None = None
    ) -> None:
        """``last``: the step of the last evaluation (a resumed run's; default: the start)."""
        super().__init__()
        self.spec = spec
        self.run_dir = run_dir
        self.every_steps = every_steps
        self.last = last
        self._env: Any = None  # the nominal evaluation env, built on first use
        self._dispersed: AscentVectorEnv | None = None  # the selection's batch, likewise

    def _on_training_start(self) -> None:
        if self.last is None:
            self.last = self.num_timesteps

    def _on_rollout_start(self) -> None:
        if self.num_timesteps - self.last >= self.every_steps:
            self.last = self.num_timesteps
            self.evaluate()

    def _on_step(self) -> bool:
        return True

    def evaluate(self) -> dict[str, Any]:
        """Fly the nominal mission (and the dispersed episodes) now; log, record and keep
        the model if it is the best."""
        from ascentgym.agents.evaluate import flight_figures, make_env, reference_optimum
        from ascentgym.baselines.guidance.policy import fly

        if self._env is None:
            self._env = make_env(self.spec)
        training = self.model.get_env()
        normalizer = training if isinstance(training, VecNormalize) else None
        reference = reference_optimum(self.spec)
        record = fly(self._env, PPOGuidance(self.model, normalizer), seed=0)
        figures = flight_figures(record.info, reference)
        figures["timesteps"] = self.num_timesteps
        episodes = self.spec.training.eval_episodes
        if episodes:
            flown = [
                flight_figures(info, reference)
                for info in fly_batch(
                    self._dispersed_env(),
                    PPOGuidance(self.model, normalizer),
                    selection_seeds(episodes),
                )
            ]
            dry = reference.scenario.vehicle.final_dry_mass_kg()
            figures["dispersed_success_rate"] = float(np.mean([e["success"] for e in flown]))
            figures["dispersed_final_mass_kg_mean"] = float(
                np.mean([e["final_mass_kg"] for e in flown])
            )
            figures["dispersed_score_kg"] = dispersed_score_kg(flown, dry)
            for key in ("dispersed_success_rate", "dispersed_score_kg"):
                self.logger.record(f"eval/{key}", figures[key])
        append_evaluation(self.run_dir, figures)
        for key in ("final_mass_kg", "dv_gap_mps"):
            self.logger.record(f"eval/{key}", figures[key])
        self.logger.record("eval/success", float(figures["success"]))
        if is_better(figures, best_figures(self.run_dir)):
            folder = save_checkpoint(self.model, self.run_dir, BEST)
            (folder / FIGURES_FILE).write_text(json.dumps(figures, indent=2) + "\n")
        return figures

    def _dispersed_env(self) -> AscentVectorEnv:
        if self._dispersed is None:
            # A faults run is picked on faulted flights.
            spec = self.spec.drawing(True, self.spec.training.faults or None)
            self._dispersed = AscentVectorEnv(
                self.spec.training.eval_episodes,
                spec,
                autoreset_mode=AutoresetMode.SAME_STEP,
                final_elements=False,  # fly_batch leaves them out
            )
        return self._dispersed
