"""PPO training on the batched ascent env, with run folders, checkpoints and resume.

A run lives in ``runs/<experiment>/<seed>-<utc time>/``::

    config.json          the resolved experiment (with the seed actually used)
    provenance.json      command line, overrides, git commit, package versions, machine
    checkpoint/          the latest model.zip, vecnormalize.pkl, state.json and resume.pkl
    model.zip            the final model (and vecnormalize.pkl beside it)
    learning_curve.csv   one row per rollout: steps, episodes, mean return, success rate,
                         final mass, how the episodes ended (cutoff, crash, envelope) and
                         the success rate of those that began at the launch state
    tensorboard/         SB3's TensorBoard logs
    metrics.json         training time, env-steps/s and the deterministic evaluation
    evaluations.csv      with ``training.eval_every_steps``: the nominal flight every N steps
    best/                the best of those evaluations (agents.best_model)

One seed drives everything: PPO's torch and numpy generators, the env copies (copy ``i``
is seeded ``seed + i``) and the action sampling. With the same config, seed and machine
(and ``training.torch_threads``), two runs give the same metrics. ``--resume`` loads the
last checkpoint with every random state and the env copies mid-flight
(:mod:`.resume_state`), so a killed and resumed run ends bit for bit as the uninterrupted
one; ``--resume`` of a finished run changes nothing.
"""

from __future__ import annotations

import functools
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from ascentgym.agents import imitation, resume_state, warm_start_cache
from ascentgym.agents.best_model import BestModelCallback
from ascentgym.agents.provenance import write_provenance
from ascentgym.agents.reference_starts import reference_flights
from ascentgym.agents.run_folder import (
    CHECKPOINT,
    CURVE_FILE,
    EVALUATIONS_FILE,
    MODEL_FILE,
    NORMALIZE_FILE,
    append_curve,
    best_figures,
    extend_run,
    load_run_spec,
    new_run_dir,
    save_checkpoint,
    truncate_rows,
)
from ascentgym.agents.vec_adapter import AscentSB3VecEnv
from ascentgym.envs.config import ExperimentSpec
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, ProgressBarCallback
from stable_baselines3.common.vec_env import VecEnv, VecFrameStack, VecMonitor, VecNormalize


def tolerance_scale(spec: ExperimentSpec, progress: float) -> float:
    """The curriculum's widening of the reward tolerances at ``progress`` in [0, 1]."""
    start, fraction = spec.training.curriculum_start_scale, spec.training.curriculum_fraction
    return float(start ** max(1.0 - progress / fraction, 0.0))


def reference_start_fraction(spec: ExperimentSpec, progress: float) -> float:
    """The fraction of episodes started on the optimum's flight at ``progress`` in [0, 1]:
    ``training.reference_start_fraction``, falling linearly to 0 over the first
    ``training.reference_start_anneal_fraction`` of the run if that is set (a jump start
    weaned off its guide as training goes on; Jiang et al. 2024, "Random Annealing Jump
    Start")."""
    fraction, anneal = (
        spec.training.reference_start_fraction,
        spec.training.reference_start_anneal_fraction,
    )
    if not anneal:
        return fraction
    return fraction * max(1.0 - progress / anneal, 0.0)


def make_training_env(spec: ExperimentSpec) -> VecEnv:
    """The batched env for training: the SB3 adapter, episode statistics, normalisation;
    its copies draw the dispersions with ``training.dispersions`` and the faults with
    ``training.faults``."""
    training = spec.training  # a flag left off keeps the env's own setting
    flown = spec.drawing(training.dispersions or None, training.faults or None)
    copies = AscentSB3VecEnv(spec.ppo.n_envs, flown)
    if spec.training.reference_start_fraction > 0:
        copies.vector_env.set_reference_starts(
            _reference_flights(spec), spec.training.reference_start_fraction
        )
    venv: VecEnv = VecMonitor(copies, info_keywords=("is_success",))
    if spec.ppo.frame_stack > 1:  # inside VecNormalize: its statistics are the stack's
        venv = VecFrameStack(venv, spec.ppo.frame_stack)
    if spec.ppo.normalize:
        return VecNormalize(
            venv, norm_obs=True, norm_reward=spec.ppo.normalize_reward, gamma=spec.ppo.gamma
        )
    return venv


def make_model(spec: ExperimentSpec, env: Any, tensorboard: Path) -> PPO:
    p = spec.ppo
    activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "elu": torch.nn.ELU}
    return PPO(
        "MlpPolicy",
        env,
        n_steps=p.n_steps,
        batch_size=p.batch_size,
        n_epochs=p.n_epochs,
        gamma=p.gamma,
        gae_lambda=p.gae_lambda,
        learning_rate=learning_rate(p.learning_rate, p.learning_rate_schedule),
        clip_range=p.clip_range,
        ent_coef=p.ent_coef,
        vf_coef=p.vf_coef,
        max_grad_norm=p.max_grad_norm,
        target_kl=p.target_kl or None,
        use_sde=p.use_sde,
        sde_sample_freq=p.sde_sample_freq,
        policy_kwargs={
            "net_arch": list(p.net_arch),
            "activation_fn": activation[p.activation_fn],
            "log_std_init": p.log_std_init,
        },
        tensorboard_log=str(tensorboard),
        seed=spec.seed,
        device="cpu",
        verbose=0,
    )


def learning_rate(rate: float, schedule: str) -> Any:
    """SB3's learning rate: a constant, or a function of the progress remaining (1 -> 0)."""
    if schedule == "linear":
        return functools.partial(_linear, rate)
    return rate


def _linear(rate: float, progress_remaining: float) -> float:
    # SB3 trains on the rollout that passes n_timesteps with 1 - steps/n_timesteps < 0
    # remaining: unclamped, that last update ran at a negative rate, and PPO's clip bounds
    # only the improving side, so it undid the policy (two runs of 2026-12-21: the final
    # models' perigee 18-32 km low, their last evaluation 0 % inside).
    return rate * max(progress_remaining, 0.0)


class RunCallback(BaseCallback):
    """Curriculum, learning curve and checkpoints of a run (at rollout boundaries)."""

    def __init__(
        self,
        spec: ExperimentSpec,
        run_dir: Path,
        scale: float | None = None,
        resume: dict[str, Any] | None = None,
        evaluator: BestModelCallback | None = None,
    ) -> None:
        """``scale``: the curriculum's widening to start from (a resumed run's);
        ``resume``: the checkpoint's :mod:`.resume_state`, whose random states are put
        back at the first rollout start; ``evaluator``: whose schedule a checkpoint saves."""
        super().__init__()
        self.spec = spec
        self.run_dir = run_dir
        self.total = spec.ppo.n_timesteps
        self.scale = spec.training.curriculum_start_scale if scale is None else scale
        self.resume = resume
        self.evaluator = evaluator
        self.wall_before_s = resume["wall_time_s"] if resume else 0.0
        self._episodes: list[dict[str, float]] = []
        self._last_saved = 0
        self._start = time.perf_counter()

    def wall_time_s(self) -> float:
        """Training wall time of the run so far, the parts before a resume included, s."""
        return self.wall_before_s + time.perf_counter() - self._start

    def _on_training_start(self) -> None:
        self._last_saved = self.num_timesteps
        self._start = time.perf_counter()

    def _on_rollout_start(self) -> None:
        if self.resume is not None:
            resume_state.restore_random(self.resume, self.model)
            self.resume = None
        progress = self.num_timesteps / self.total
        if self.spec.training.reference_start_anneal_fraction:
            copies = self.training_env.unwrapped.vector_env
            source, _ = copies.reference_starts
            fraction = reference_start_fraction(self.spec, progress)
            copies.set_reference_starts(source, fraction)
            self.logger.record("curriculum/reference_start_fraction", fraction)
        training = self.spec.training
        if training.imitation_flights and training.imitation_critic_steps:  # a warm start's
            frozen = self.num_timesteps < training.imitation_critic_steps
            imitation.freeze_actor(self.model, frozen)
        if self.spec.training.curriculum == "schedule":
            self.scale = tolerance_scale(self.spec, progress)
        self.training_env.set_attr("tolerance_scale", self.scale)
        self.logger.record("curriculum/tolerance_scale", self.scale)
        if self.num_timesteps - self._last_saved >= self.spec.training.checkpoint_every_steps:
            self.checkpoint()
            self._last_saved = self.num_timesteps

    def checkpoint(self) -> None:
        """Save everything a resumed run needs to go on as this one would."""
        last = self.evaluator.last if self.evaluator is not None else None
        state = resume_state.capture(self.model, last, self.wall_time_s())
        save_checkpoint(self.model, self.run_dir, resume=state)

    def _on_step(self) -> bool:
        for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
            if done:
                self._episodes.append(info)
        return True

    def _on_rollout_end(self) -> None:
        episodes, self._episodes = self._episodes, []
        from_launch = [e for e in episodes if e["start_time_s"] == 0.0]
        buffer = self.model.ep_info_buffer
        row = {
            "timesteps": self.num_timesteps,
            "episodes": len(episodes),
            "mean_return": float(np.mean([e["r"] for e in buffer])) if buffer else math.nan,
            "success_rate": _mean(e["is_success"] for e in episodes),
            "mean_final_mass_kg": _mean(e["final_mass_kg"] for e in episodes),
            "tolerance_scale": self.scale,
            "cutoff_rate": _mean(e["cut_off"] for e in episodes),
            "crash_rate": _mean(e["crashed"] for e in episodes),
            "envelope_violation_rate": _mean(e["envelope_violated"] for e in episodes),
            "launch_start_episodes": len(from_launch),
            "launch_start_success_rate": _mean(e["is_success"] for e in from_launch),
        }
        append_curve(self.run_dir, row)
        self.logger.record("rollout/success_rate_mission_tolerance", row["success_rate"])
        self.logger.record("rollout/final_mass_kg", row["mean_final_mass_kg"])
        for name in ("cutoff_rate", "crash_rate", "envelope_violation_rate"):
            self.logger.record(f"rollout/{name}", row[name])
        training = self.spec.training
        if training.curriculum == "success" and episodes:
            reached = _mean(e["is_success_widened"] for e in episodes)
            if reached >= training.curriculum_success_rate:
                self.scale = max(1.0, self.scale * training.curriculum_shrink)


def _mean(values: Any) -> float:
    values = list(values)
    return float(np.mean(values)) if values else math.nan


class ReferenceOptimumError(RuntimeError):
    """The optimum that picks the reference starts was not found (an infeasible mission)."""


class FinishedRunError(RuntimeError):
    """``--resume`` of a run that has trained all its steps: nothing to do."""


def _reference_flights(spec: ExperimentSpec) -> Any:
    """:func:`reference_flights`, with a failure said in the user's terms, on one line."""
    try:
        return reference_flights(spec)
    except RuntimeError as error:  # the optimum did not converge (NotConvergedError too)
        first = str(error).split(";")[0].splitlines()[0]
        raise ReferenceOptimumError(
            f"the reference optimum could not be found ({first}); the vehicle may not "
            "reach the orbit. To train without reference starts: --set "
            "training.reference_start_fraction=0"
        ) from None
    except ValueError as error:  # its replay ends before reference_start_max_s
        raise ReferenceOptimumError(f"{error}; lower it or set it to the optimum's") from None


def _resumed(
    spec: ExperimentSpec, run_dir: Path
) -> tuple[PPO, VecMonitor | VecNormalize, int, float | None, dict[str, Any] | None]:
    """The model and env of a run's checkpoint, its step, curriculum scale and the rest of
    its state (:mod:`.resume_state`; ``None`` in checkpoints of older versions, which
    resume on re-seeded copies)."""
    checkpoint = run_dir / CHECKPOINT
    info = json.loads((checkpoint / "state.json").read_text())
    done = int(info["num_timesteps"])
    state = resume_state.read(checkpoint)
    if state is None:
        env = make_training_env(spec)
    else:
        env = VecMonitor(state["copies"], info_keywords=("is_success",))
    if spec.ppo.normalize:
        env = VecNormalize.load(str(checkpoint / NORMALIZE_FILE), _monitor_of(env))
    model = PPO.load(checkpoint / MODEL_FILE, env=env, device="cpu", force_reset=state is None)
    if state is None:
        model.set_random_seed(spec.seed + done)
    else:
        resume_state.restore_env(state, env)
        resume_state.restore_model(state, model)
    return model, env, done, info.get("tolerance_scale"), state


def _monitor_of(env: VecMonitor | VecNormalize) -> VecMonitor:
    return env.venv if isinstance(env, VecNormalize) else env


def train(
    spec: ExperimentSpec,
    runs_root: Path = Path("runs"),
    overrides: list[str] | tuple[str, ...] = (),
    resume: Path | None = None,
    progress_bar: bool = True,
    extend_to: int | None = None,
) -> tuple[Path, dict[str, Any]]:
    """Train (or resume) a PPO run; returns the run folder and its metrics.

    ``extend_to`` (with ``resume``) raises the run's total steps; the new total is saved
    in its ``config.json`` and the command in ``provenance.json``'s ``extensions``.
    Resuming a run that has trained all its steps raises :class:`FinishedRunError` and
    changes nothing; a mission whose reference optimum is not found raises
    :class:`ReferenceOptimumError` before a run folder is made."""
    run_dir = runs_root
    if resume is not None:
        run_dir = Path(resume)
        spec = load_run_spec(run_dir)
        if extend_to is None and _finished(spec, run_dir):
            raise FinishedRunError(
                f"{run_dir} is finished ({spec.ppo.n_timesteps} steps); nothing changed. "
                "To train it further: --resume RUN_DIR --timesteps N"
            )
        if extend_to is not None:
            spec = extend_run(run_dir, spec, extend_to)
    elif extend_to is not None:
        raise ValueError("extend_to applies to a resumed run")
    torch.set_num_threads(spec.training.torch_threads)
    state = None
    warm_s = 0.0  # the imitation warm start's wall time, counted in the training's
    if resume is not None and (run_dir / CHECKPOINT / MODEL_FILE).exists():
        model, env, done, scale, state = _resumed(spec, run_dir)
        truncate_rows(run_dir / CURVE_FILE, done)
        truncate_rows(run_dir / EVALUATIONS_FILE, done, keep_equal=False)
    else:
        env = make_training_env(spec)
        if resume is None:
            run_dir = new_run_dir(spec, runs_root)
            write_provenance(run_dir, spec, overrides)
        model = make_model(spec, env, run_dir / "tensorboard")
        if spec.training.imitation_flights:
            warm_s = warm_start(spec, model, env, run_dir, progress_bar)
        done = 0
        scale = None
        (run_dir / CURVE_FILE).unlink(missing_ok=True)
    evaluator = None
    if spec.training.eval_every_steps:
        last = state["last_evaluation"] if state else None
        evaluator = BestModelCallback(spec, run_dir, spec.training.eval_every_steps, last)
    run = RunCallback(spec, run_dir, scale, state, evaluator)
    run.wall_before_s += warm_s
    callbacks: list[BaseCallback] = [run, *([evaluator] if evaluator else [])]
    if progress_bar:
        callbacks.append(ProgressBarCallback())
    remaining = max(spec.ppo.n_timesteps - done, 0)
    # With nothing remaining (killed after its final checkpoint, before its metrics) learn
    # trains no step but starts the callbacks, which the final evaluation and checkpoint use.
    model.learn(
        remaining,
        callback=CallbackList(callbacks),
        reset_num_timesteps=resume is None,
        tb_log_name="ppo",
    )
    wall = run.wall_time_s()
    if evaluator is not None:
        # The final model competes for best/ too (again after such a kill: resuming
        # dropped the evaluation row of the checkpoint's step).
        evaluator.evaluate()
    run.checkpoint()
    model.save(run_dir / MODEL_FILE)
    if isinstance(env, VecNormalize):
        env.save(str(run_dir / NORMALIZE_FILE))
    metrics = training_metrics(spec, run_dir, wall, remaining, wall - run.wall_before_s)
    env.close()
    return run_dir, metrics


def warm_start(
    spec: ExperimentSpec, model: PPO, env: VecEnv, run_dir: Path, progress: bool
) -> float:
    """The imitation warm start (:func:`.imitation.warm_start`, kept per experiment and
    seed by :mod:`.warm_start_cache`), its figures written to ``imitation.json``; returns
    its wall time in this run, s."""
    figures = warm_start_cache.cached_warm_start(spec, model, env, progress)
    (run_dir / imitation.FIGURES_FILE).write_text(json.dumps(figures, indent=2) + "\n")
    return figures["wall_time_s"]


def _finished(spec: ExperimentSpec, run_dir: Path) -> bool:
    """Has the run trained all its steps (its final model and metrics written)?"""
    state = run_dir / CHECKPOINT / "state.json"
    if not (state.exists() and (run_dir / "metrics.json").exists()):
        return False
    return json.loads(state.read_text())["num_timesteps"] >= spec.ppo.n_timesteps


def training_metrics(
    spec: ExperimentSpec, run_dir: Path, wall_s: float, steps: int, session_wall_s: float
) -> dict[str, Any]:
    """Write ``metrics.json``: training figures plus the deterministic nominal flight.

    ``wall_s``: the run's training wall time, the parts before resumes included (s);
    ``steps`` env steps were trained in this session's ``session_wall_s``."""
    from ascentgym.agents.evaluate import evaluate_policy_nominal

    resumed = (run_dir / "metrics.json").exists()  # trained on after it had finished
    metrics = {
        "experiment": spec.name,
        "seed": spec.seed,
        "training": {
            "timesteps": spec.ppo.n_timesteps,
            "wall_time_s": wall_s,
            "env_steps_per_s": steps / session_wall_s if session_wall_s > 0 else math.nan,
            "resumed": resumed,
        },
        "nominal": evaluate_policy_nominal(run_dir, spec),
    }
    best = best_figures(run_dir)
    if best is not None:
        metrics["best"] = best
    (run_dir / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    return metrics
