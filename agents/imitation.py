"""Imitation warm start: before PPO, the policy learns each dispersed flight's own optimum.

With ``training.imitation_flights`` = N > 0, N dispersed draws (seeds
:data:`IMITATION_SEED` + k, apart from the training copies' ``seed + i``, the model
selection's and ``ascentgym evaluate``'s seeds) are each solved for their own
Euler-Lagrange optimum (:func:`~ascentgym.agents.own_optimum.flight_solution`, warm from
the nominal one) and flown open loop from the pad in a batch of the training env's own
task. Every control step gives a pair (observation, the optimum's pitch command), and the
actor's mean is fitted to them by least squares (behaviour cloning: learning optimal
control from optimal trajectories, Sánchez-Sánchez & Izzo, "Real-time optimal control via
deep neural networks: study on landing problems", JGCD 41(5), 2018). The observation
normaliser is set to the demonstrations' statistics and then frozen: the actor was fitted
on them, so PPO's rollouts must not move them.

PPO then trains on from that policy, its exploration noise set to ``ppo.log_std_init``;
for the first ``training.imitation_critic_steps`` env steps only the value function
learns (the actor is frozen), so a critic that starts untrained cannot pull the cloned
actor off the optimum before it knows the returns. The policy still commands the pitch
itself from its own observations: the optimum only supplies the regression targets.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from ascentgym.agents.own_optimum import (
    cache_folder,
    flight_scenario,
    flight_solution,
    save_npz,
)
from ascentgym.baselines.optimal.plan import make_plan
from ascentgym.envs.config import ExperimentSpec
from ascentgym.envs.physics.schema import to_dict
from ascentgym.envs.task import AscentTask
from gymnasium.utils import seeding
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize
from tqdm import tqdm

#: First seed of the demonstrations' dispersed draws (training copies: ``seed + i``;
#: model selection: 2,000,000 + k; ``ascentgym evaluate``: 1,000,000 + k).
IMITATION_SEED = 3_000_000
#: Behaviour-cloning optimiser: Adam starting at this rate, annealed to 0 over the epochs
#: (cosine), minibatches of this size. The annealing halves the action error of the last
#: stage's flight (0.0014-0.0037 rms against 0.0038-0.0060 at a constant rate, on 20 % of
#: the demonstrations held out), where the orbit is decided.
CLONING_LEARNING_RATE = 1e-3
CLONING_BATCH = 512
#: Demonstrations and expert labels keep the dynamic pressure below this fraction of the
#: mission's limit: the optimum carries no q limit, peaks at 82-100 % of it over the draws
#: (91 % nominally), and a student that flies like it on the densest draws breaks the limit.
Q_MARGIN = 0.93
#: The DAgger expert re-plans each flight's own optimum from the state flown this often,
#: s, so that its label answers the state the student is in, not where its last plan was.
EXPERT_REPLAN_INTERVAL_S = 5.0
#: ... and stops after this many failed re-plans in a row: the student has flown where the
#: target is out of reach, and its labels there are the last plan's.
EXPERT_MAX_FAILED_REPLANS = 2
#: Part of the demonstrations' cache key: raised whenever they change for the same spec.
CACHE_VERSION = 2
#: A run folder's record of its warm start.
FIGURES_FILE = "imitation.json"


@dataclass(frozen=True)
class Demonstrations:
    """Observation rows (raw, as the env gives them) of the flights that reach the orbit
    inside the envelope, the optimum's actions in [-1, 1] and the index of the flight each
    row is from; per solved flight its seed and final
    :meth:`~ascentgym.envs.task.AscentTask.final_values`; ``asked``: the draws tried (a
    draw whose optimum no method solves gives no flight)."""

    observations: np.ndarray
    actions: np.ndarray
    flight_of_row: np.ndarray
    seeds: list[int]
    finals: dict[str, np.ndarray]
    asked: int

    @property
    def flights(self) -> int:
        return len(self.seeds)


def imitation_seeds(flights: int) -> list[int]:
    """The seeds of the demonstrations' draws."""
    return [IMITATION_SEED + k for k in range(flights)]


def dagger_seeds(training: Any, round_: int) -> list[int]:
    """The seeds of DAgger round ``round_``'s draws (``training``: a ``TrainingSpec``),
    after the demonstrations' and the earlier rounds'."""
    first = IMITATION_SEED + training.imitation_flights
    first += round_ * training.imitation_dagger_flights
    return list(range(first, first + training.imitation_dagger_flights))


def demonstrations(spec: ExperimentSpec, flights: int, progress: bool = True) -> Demonstrations:
    """Fly the own optimum of ``flights`` dispersed draws open loop, each in the env copy of
    its own seed, and keep every control step's (observation, action) until it ends."""
    from ascentgym.agents.evaluate import reference_optimum

    dispersed = spec.drawing(dispersions=True)
    reference = reference_optimum(spec)
    seeds, plans = [], []
    for seed in tqdm(imitation_seeds(flights), desc="demonstrations", disable=not progress):
        draw = flight_scenario(dispersed, reference.scenario, seed)
        _, solution, _, _ = flight_solution(reference.shooting, draw)
        if solution is not None:  # a draw no method solves gives no demonstration
            seeds.append(seed)
            plans.append(make_plan(draw, solution))
    task = AscentTask(dispersed, batch=len(seeds))
    task.start([seeding.np_random(s)[0] for s in seeds])
    flying = np.ones(len(seeds), dtype=bool)
    peak_q_pa = np.zeros(len(seeds))
    observations, actions, rows = [], [], []
    while flying.any():
        middle = np.asarray(task.flight.t) + 0.5 * task.dt
        pitch = np.array(
            [np.interp(t, p.times_s, p.pitch_rad) for t, p in zip(middle, plans, strict=True)]
        )
        action = task.action_for_pitch(pitch)
        observations.append(task.observation()[flying])
        actions.append(action[flying])
        rows.append(np.flatnonzero(flying))
        _, terminated, truncated = task.step(action, flying)
        peak_q_pa = np.where(
            flying, np.maximum(peak_q_pa, task.flight.max_dynamic_pressure), peak_q_pa
        )
        flying &= ~np.asarray(terminated | truncated)
    finals = {key: np.asarray(value) for key, value in task.final_values().items()}
    finals["peak_dynamic_pressure_pa"] = peak_q_pa
    flight_of_row = np.concatenate(rows)
    # Only flights that reach the orbit with q below Q_MARGIN of the limit teach: the
    # optimum carries no dynamic-pressure limit; the DAgger expert's labels, which keep
    # the margin, teach the denser draws.
    inside = peak_q_pa <= Q_MARGIN * task.scenario.max_dynamic_pressure_pa
    kept = (finals["is_success"] & inside)[flight_of_row]
    return Demonstrations(
        np.concatenate(observations)[kept],
        np.concatenate(actions)[kept],
        flight_of_row[kept],
        seeds,
        finals,
        flights,
    )


def cached_demonstrations(
    spec: ExperimentSpec, flights: int, progress: bool = True, folder: Path | None = None
) -> Demonstrations:
    """:func:`demonstrations`, kept in ``folder`` (default
    ``~/.cache/ascentgym/demonstrations``) under a hash of what decides them: the
    vehicle, mission, dispersions and env spec, the number of flights and
    :data:`CACHE_VERSION`; they do not depend on the training seed."""
    text = json.dumps(
        [to_dict((spec.vehicle, spec.mission, spec.dispersions, spec.env)), flights, CACHE_VERSION],
        sort_keys=True,
    )
    key = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = (folder or cache_folder().parent / "demonstrations") / f"{key}.npz"
    if path.is_file():
        with np.load(path) as stored:
            finals = {k[len("final_") :]: stored[k] for k in stored.files if k.startswith("final_")}
            return Demonstrations(
                stored["observations"],
                stored["actions"],
                stored["flight_of_row"],
                [int(s) for s in stored["seeds"]],
                finals,
                int(stored["asked"]),
            )
    shown = demonstrations(spec, flights, progress)
    save_npz(
        path,
        observations=shown.observations,
        actions=shown.actions,
        flight_of_row=shown.flight_of_row,
        seeds=np.array(shown.seeds),
        asked=shown.asked,
        **{f"final_{k}": v for k, v in shown.finals.items()},
    )
    return shown


@dataclass
class ExpertLabels:
    """A guidance law for :func:`~ascentgym.baselines.guidance.policy.fly` that flies the
    ``student`` while asking the ``expert`` what it would command at every state the
    student visits (DAgger's data collection, Ross, Gordon & Bagnell, "A reduction of
    imitation learning and structured prediction to no-regret online learning", AISTATS
    2011); the pairs pile up in ``observations`` and ``labels``."""

    student: Any
    expert: Any
    observations: list[np.ndarray]
    labels: list[np.ndarray]
    name: str = "dagger"

    def reset(self, task: Any) -> None:
        self.student.reset(task)
        self.expert.reset(task)

    def action(self, observation: np.ndarray, task: Any) -> np.ndarray:
        self.observations.append(np.asarray(observation, dtype=np.float32))
        self.labels.append(np.asarray(self.expert.action(observation, task), dtype=np.float32))
        return self.student.action(observation, task)


def expert_labels(
    spec: ExperimentSpec,
    model: PPO,
    env: Any,
    seeds: list[int],
    progress: bool = True,
    workers: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One DAgger round: ``model`` (deterministic, normalised by ``env``'s statistics) flies
    the dispersed draw of each seed, and every state it visits is labelled by that flight's
    own optimum re-planned from the state flown (:func:`draw_expert`). The flights are
    shared among ``workers`` forked processes (default: the cores this process may use);
    each depends on its seed alone, so the pairs, in seed order, are the same for any
    number of workers."""
    from ascentgym.agents.evaluate import make_env, reference_optimum
    from ascentgym.agents.ppo_policy import PPOGuidance

    global _ROUND
    normalizer = env if isinstance(env, VecNormalize) else None
    student = PPOGuidance(model, normalizer, float64=False)  # as PPO's rollouts act
    dispersed = spec.drawing(dispersions=True)
    _ROUND = (student, reference_optimum(spec), dispersed, make_env(spec, dispersions=True))
    workers = min(len(seeds), workers or len(os.sched_getaffinity(0)))
    bar = {"desc": "expert labels", "unit": "flight", "total": len(seeds), "disable": not progress}
    try:
        if workers <= 1:
            flown = list(tqdm(map(_labelled_flight, seeds), **bar))
        else:  # forked: the workers inherit the round (model, optimum, env), nothing pickled
            context = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(workers, mp_context=context) as pool:
                flown = list(tqdm(pool.map(_labelled_flight, seeds), **bar))
    finally:
        _ROUND = None
    pairs = [f for f in flown if f is not None]  # a draw no method solves labels nothing
    return np.concatenate([o for o, _ in pairs]), np.concatenate([a for _, a in pairs])


#: The DAgger round being flown (student, nominal optimum, dispersed spec, env), set by
#: :func:`expert_labels` for its flights and the workers it forks.
_ROUND: tuple[Any, Any, ExperimentSpec, Any] | None = None


def _labelled_flight(seed: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The student's flight of the draw ``seed`` with the expert's label at every state."""
    from ascentgym.baselines.guidance.policy import fly

    assert _ROUND is not None
    student, reference, dispersed, flown = _ROUND
    expert = draw_expert(dispersed, reference, seed)
    if expert is None:
        return None
    observations: list[np.ndarray] = []
    labels: list[np.ndarray] = []
    fly(flown, ExpertLabels(student, expert, observations, labels), seed=seed)
    return np.stack(observations), np.stack(labels)


def draw_expert(dispersed: ExperimentSpec, reference: Any, seed: int) -> Any:
    """The DAgger expert of the draw ``seed``: the closed-loop optimum
    (:class:`~ascentgym.baselines.guidance.closed_loop.ClosedLoopOptimum`) planning on the
    draw's own vehicle and air in calm air (the costates carry no wind; the flown state
    carries it), from that draw's own optimum, every :data:`EXPERT_REPLAN_INTERVAL_S`,
    with q below :data:`Q_MARGIN` of the limit, until :data:`EXPERT_MAX_FAILED_REPLANS`
    fail in a row; None when the draw's optimum is not solved. ``reference``: the nominal
    optimum (:func:`~ascentgym.agents.evaluate.reference_optimum`)."""
    from ascentgym.baselines.guidance.closed_loop import ClosedLoopOptimum

    draw = flight_scenario(dispersed, reference.scenario, seed)
    _, solution, _, _ = flight_solution(reference.shooting, draw)
    if solution is None:
        return None
    return ClosedLoopOptimum(
        replan_interval_s=EXPERT_REPLAN_INTERVAL_S,
        initial=solution,
        q_margin=Q_MARGIN,
        model=replace(draw, wind=reference.scenario.wind),
        max_failed_replans=EXPERT_MAX_FAILED_REPLANS,
        # Its direct plans are unbounded and refused outside the action range, as when
        # the shipped policy's warm start was labelled: bounding them changed 13 of
        # 3,092 labels in one measured round (the last seconds of one flight), and so
        # every warm start.
        bounded_direct=False,
    )


def clone(
    model: PPO,
    env: Any,
    shown: Demonstrations,
    epochs: int,
    seed: int,
    more: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, float]:
    """Fit ``model``'s actor mean to ``shown`` and the ``more`` (observations, actions)
    pairs, if any (mean squared action error, ``epochs`` passes), after starting
    ``env``'s ``VecNormalize`` (if any) from the demonstrations' observation statistics
    and freezing it (:func:`freeze_normalizer`);
    returns the first and last epoch's mean loss."""
    observations = shown.observations.astype(np.float64)
    actions = shown.actions
    if isinstance(env, VecNormalize):
        freeze_normalizer(
            env, observations.mean(axis=0), observations.var(axis=0), float(len(observations))
        )
    if more is not None:
        observations = np.concatenate((observations, more[0]))
        actions = np.concatenate((actions, more[1]))
    if isinstance(env, VecNormalize):
        observations = env.normalize_obs(observations)
    inputs = torch.as_tensor(observations, dtype=torch.float32)
    targets = torch.as_tensor(actions, dtype=torch.float32)
    policy = model.policy
    fitted = [p for p in actor_parameters(model) if p is not policy.log_std]  # not the noise
    optimiser = torch.optim.Adam(fitted, lr=CLONING_LEARNING_RATE)
    annealing = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, epochs)
    rng = np.random.default_rng(seed)
    losses = []
    policy.set_training_mode(True)
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(len(inputs)))
        total = 0.0
        for start in range(0, len(order), CLONING_BATCH):
            rows = order[start : start + CLONING_BATCH]
            features = policy.extract_features(inputs[rows], policy.pi_features_extractor)
            mean = policy.action_net(policy.mlp_extractor.forward_actor(features))
            loss = torch.mean((mean - targets[rows]) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += loss.item() * len(rows)
        losses.append(total / len(inputs))
        annealing.step()
    policy.set_training_mode(False)
    return {"first_epoch_loss": losses[0], "last_epoch_loss": losses[-1]}


def warm_start(spec: ExperimentSpec, model: PPO, env: Any, progress: bool) -> dict[str, Any]:
    """Clone the demonstrations of ``training.imitation_flights`` draws into ``model``,
    then run ``training.imitation_dagger_rounds`` DAgger rounds, each refitting on every
    pair so far; returns the draws solved, the pairs, the last fit's first and last loss
    and the wall time, s."""
    started = time.perf_counter()
    training = spec.training
    shown = cached_demonstrations(spec, training.imitation_flights, progress)
    epochs = training.imitation_epochs
    fit = clone(model, env, shown, epochs, spec.seed)
    labelled: tuple[np.ndarray, np.ndarray] | None = None
    for round_ in range(training.imitation_dagger_rounds):
        observations, labels = expert_labels(
            spec, model, env, dagger_seeds(training, round_), progress
        )
        if labelled is not None:
            observations = np.concatenate((labelled[0], observations))
            labels = np.concatenate((labelled[1], labels))
        labelled = (observations, labels)
        fit = clone(model, env, shown, epochs, spec.seed + round_ + 1, labelled)
    return {
        "flights": shown.flights,
        "asked": shown.asked,
        "inside_tolerances": int(np.sum(shown.finals["is_success"])),
        "pairs": len(shown.actions),
        "dagger_rounds": training.imitation_dagger_rounds,
        "dagger_pairs": 0 if labelled is None else len(labelled[1]),
        **fit,
        "wall_time_s": time.perf_counter() - started,
    }


def freeze_normalizer(env: VecNormalize, mean: np.ndarray, var: np.ndarray, count: float) -> None:
    """Set ``env``'s observation statistics and freeze them: the actor is fitted on them,
    so PPO's rollouts must not move them."""
    env.obs_rms.mean = mean
    env.obs_rms.var = var
    env.obs_rms.count = count
    env.training = False


def actor_parameters(model: PPO) -> list[torch.nn.Parameter]:
    """The parameters only the actor uses (its hidden layers, action head and noise)."""
    policy = model.policy
    return [
        *policy.mlp_extractor.policy_net.parameters(),
        *policy.action_net.parameters(),
        policy.log_std,
    ]


def freeze_actor(model: PPO, frozen: bool) -> None:
    """Freeze (or free) the actor, so that PPO's updates train only the value function."""
    for parameter in actor_parameters(model):
        parameter.requires_grad_(not frozen)
