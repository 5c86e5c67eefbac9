"""The imitation warm start (issue 15): demonstrations from each draw's own optimum, the
actor fitted to them, and the critic-only steps after it."""

from __future__ import annotations

import json

import ascentgym.envs.registration  # noqa: F401  (registers the envs)
import numpy as np
import pytest
import torch
from ascentgym.agents import imitation
from ascentgym.agents.best_model import SELECTION_SEED
from ascentgym.agents.evaluate import EVAL_SEED, make_env, reference_optimum
from ascentgym.agents.laws import tuned_programme
from ascentgym.agents.own_optimum import flight_scenario, flight_solution
from ascentgym.agents.ppo_policy import PPOGuidance
from ascentgym.agents.train import make_model, make_training_env, train
from ascentgym.baselines.guidance.open_loop import OpenLoopOptimum
from ascentgym.baselines.guidance.policy import fly
from ascentgym.baselines.guidance.programmes import classic_programmes
from ascentgym.baselines.optimal.plan import make_plan
from ascentgym.envs.config import ExperimentSpec, load_experiment
from ascentgym.envs.physics.schema import to_dict
from ascentgym.experiments import EXPERIMENTS_DIR
from stable_baselines3 import PPO

#: Two draws, a tiny PPO (4 copies, 32-step rollouts): fast enough for the suite.
TINY = (
    "ppo.n_envs=4",
    "ppo.n_steps=32",
    "ppo.batch_size=64",
    "ppo.n_epochs=2",
    "ppo.n_timesteps=256",
    "training.eval_every_steps=0",
    "training.reference_start_fraction=0",
    "training.imitation_flights=2",
    "training.imitation_epochs=40",
    "training.imitation_dagger_rounds=0",
)


#: A dispersed draw for the DAgger test (an evaluation seed: no training draws it).
SEED = EVAL_SEED + 3


@pytest.fixture(scope="module")
def spec() -> ExperimentSpec:
    return load_experiment(None, TINY)


#: Demonstration flights: the third draw's optimum peaks at 95.7 kPa, above the margin.
FLIGHTS = 3


@pytest.fixture(scope="module")
def shown(spec):
    return imitation.demonstrations(spec, FLIGHTS, progress=False)


def test_the_demonstration_seeds_are_apart_from_training_selection_and_evaluation():
    training = load_experiment(
        None, ["training.imitation_flights=4096", "training.imitation_dagger_flights=4096"]
    ).training  # the most flights the schema allows, and 100 rounds
    seeds = set(imitation.imitation_seeds(4096))
    for round_ in range(100):
        seeds |= set(imitation.dagger_seeds(training, round_))
    assert len(seeds) == 4096 * 101
    for first in (EVAL_SEED, SELECTION_SEED):
        assert not seeds & set(range(first, first + 4096))
    assert min(seeds) > 4096  # training copies are seeded seed + i, i < n_envs <= 4096


def test_each_demonstration_is_its_draws_own_optimum_flown_to_the_orbit(spec, shown):
    """Each flight flies its draw's own optimum open loop: inside the tolerances with the
    optimum's final mass to 0.5 % (issue 3's replay bound)."""
    reference = reference_optimum(spec)
    assert shown.flights == shown.asked == FLIGHTS
    for k, seed in enumerate(shown.seeds):
        drawn = flight_scenario(spec, reference.scenario, seed)
        _, _, mass, _ = flight_solution(reference.shooting, drawn)
        assert shown.finals["is_success"][k]
        assert shown.finals["final_mass_kg"][k] == pytest.approx(mass, rel=5e-3)


def test_only_flights_below_the_q_margin_teach(spec, shown):
    """The optimum carries no q limit: a flight that passes Q_MARGIN of the limit gives no
    pair, the others every control step of theirs; the recorded peak is the flight's own
    (its observed q / q_max at every step, 13th entry, never above it)."""
    limit = reference_optimum(spec).scenario.max_dynamic_pressure_pa
    peaks = shown.finals["peak_dynamic_pressure_pa"]
    above = peaks > imitation.Q_MARGIN * limit
    assert above.tolist() == [False, False, True]
    assert sorted(set(shown.flight_of_row.tolist())) == [0, 1]
    for k in (0, 1):
        observed = shown.observations[shown.flight_of_row == k, 13].max() * limit
        assert observed <= peaks[k] * (1 + 1e-6)
        assert observed > 0.98 * peaks[k]


def test_the_demonstrations_rows_are_the_flights_the_single_env_flies(spec, shown):
    """Flight k's recorded actions, flown again in the single dispersed env of its seed,
    give its recorded observations row for row and its final mass."""
    env = make_env(spec, dispersions=True)
    for k, seed in enumerate(shown.seeds[:2]):  # the two that teach
        rows = shown.flight_of_row == k
        observation, _ = env.reset(seed=seed)
        flown = [observation]
        for action in shown.actions[rows]:
            observation, _, terminated, truncated, info = env.step(action)
            flown.append(observation)
        assert terminated or truncated
        np.testing.assert_allclose(flown[:-1], shown.observations[rows], rtol=1e-9, atol=1e-9)
        assert info["final_mass_kg"] == pytest.approx(shown.finals["final_mass_kg"][k], rel=1e-12)


def test_the_demonstrations_are_cached_per_spec_and_not_flown_again(
    spec, shown, tmp_path, monkeypatch
):
    first = imitation.cached_demonstrations(spec, FLIGHTS, progress=False, folder=tmp_path)
    np.testing.assert_array_equal(first.actions, shown.actions)

    def refuse(*args, **kwargs):
        raise AssertionError("the cached demonstrations were flown again")

    monkeypatch.setattr(imitation, "demonstrations", refuse)
    again = imitation.cached_demonstrations(spec, FLIGHTS, progress=False, folder=tmp_path)
    np.testing.assert_array_equal(again.observations, shown.observations)
    np.testing.assert_array_equal(again.flight_of_row, shown.flight_of_row)
    assert again.seeds == shown.seeds
    assert again.finals["final_mass_kg"].tolist() == shown.finals["final_mass_kg"].tolist()
    other = load_experiment(None, (*TINY, "env.observe_thrust_acceleration=false"))
    with pytest.raises(AssertionError, match="flown again"):  # another spec: another key
        imitation.cached_demonstrations(other, FLIGHTS, progress=False, folder=tmp_path)


def test_cloning_fits_the_actor_mean_to_the_optimum_and_starts_the_normaliser(
    spec, shown, tmp_path
):
    env = make_training_env(spec)
    model = make_model(spec, env, tmp_path)
    critic = [p.detach().clone() for p in model.policy.value_net.parameters()]
    fit = imitation.clone(model, env, shown, epochs=400, seed=0)
    assert fit["last_epoch_loss"] < 0.1 * fit["first_epoch_loss"]
    np.testing.assert_allclose(env.obs_rms.mean, shown.observations.astype(float).mean(axis=0))
    predicted, _ = model.predict(env.normalize_obs(shown.observations), deterministic=True)
    error = np.sqrt(np.mean((np.clip(predicted, -1, 1) - shown.actions) ** 2))
    assert error == pytest.approx(np.sqrt(fit["last_epoch_loss"]), rel=0.5)
    assert error < 0.05  # 3 deg of the 120 deg action range
    for before, after in zip(critic, model.policy.value_net.parameters(), strict=True):
        assert torch.equal(before, after)  # cloning trains the actor only


def test_a_frozen_actor_leaves_ppo_training_only_the_value_function(spec, tmp_path):
    env = make_training_env(spec)
    model = make_model(spec, env, tmp_path)
    actor = [p.detach().clone() for p in imitation.actor_parameters(model)]
    critic = [p.detach().clone() for p in model.policy.value_net.parameters()]
    imitation.freeze_actor(model, True)
    model.learn(256)  # two rollouts: the linear rate is 0 after the last
    for before, after in zip(actor, imitation.actor_parameters(model), strict=True):
        assert torch.equal(before, after)
    assert any(
        not torch.equal(before, after)
        for before, after in zip(critic, model.policy.value_net.parameters(), strict=True)
    )
    imitation.freeze_actor(model, False)
    assert all(p.requires_grad for p in imitation.actor_parameters(model))


def test_dagger_flies_the_student_and_records_the_experts_command_at_its_states(spec):
    """The flight is the student's own (the same final mass as the student flying alone);
    each label is what the expert commands at the state the student reached."""
    reference = reference_optimum(spec)
    student = tuned_programme(spec, classic_programmes()["linear_tangent"])
    env = make_env(spec, dispersions=True)
    alone = fly(env, student, seed=SEED).info
    law = imitation.ExpertLabels(student, reference.open_loop, [], [])
    labelled = fly(env, law, seed=SEED).info
    assert labelled["final_mass_kg"] == alone["final_mass_kg"]
    observation, _ = env.reset(seed=SEED)
    student.reset(env.unwrapped.task)
    for seen, label in zip(law.observations, law.labels, strict=True):
        np.testing.assert_array_equal(seen, observation)
        task = env.unwrapped.task
        np.testing.assert_array_equal(label, reference.open_loop.action(observation, task))
        observation, *_ = env.step(student.action(observation, task))
    assert not np.array_equal(law.labels[200], student.action(law.observations[200], task))


#: A draw whose own optimum, flown open loop, misses the orbit (its wind is not in it).
MISSED_OPEN_LOOP = imitation.IMITATION_SEED + 12


def test_the_dagger_expert_replans_its_draws_own_optimum_and_reaches_the_orbit(spec):
    """The expert plans on the draw's own vehicle and air in calm air, from the draw's
    own optimum; re-planning every 5 s from the state flown, it reaches the orbit to 1 km
    inside the q margin on a draw whose optimum flown open loop misses it."""
    reference = reference_optimum(spec)
    dispersed = load_experiment(None, (*TINY, "dispersions.enabled=true"))
    expert = imitation.draw_expert(dispersed, reference, MISSED_OPEN_LOOP)
    drawn = flight_scenario(dispersed, reference.scenario, MISSED_OPEN_LOOP)
    planned, flown = expert.model.vehicle, drawn.vehicle
    assert planned.density_scale == flown.density_scale != 1.0
    assert [g.thrust_vac_n for g in planned.groups] == [g.thrust_vac_n for g in flown.groups]
    assert drawn.wind is not reference.scenario.wind
    assert expert.model.wind is reference.scenario.wind
    env = make_env(spec, dispersions=True)
    _, solution, _, _ = flight_solution(reference.shooting, drawn)
    plan = make_plan(drawn, solution)
    replay = OpenLoopOptimum(plan.times_s, plan.pitch_rad)
    assert not fly(env, replay, seed=MISSED_OPEN_LOOP).info["is_success"]
    info = fly(env, expert, seed=MISSED_OPEN_LOOP).info
    assert info["is_success"] and not info["envelope_violated"]
    assert max(abs(info["perigee_error_m"]), abs(info["apogee_error_m"])) < 1e3
    intervals = np.diff([r.time_s for r in expert.replans if r.trigger == "interval"])
    assert np.median(intervals) == pytest.approx(imitation.EXPERT_REPLAN_INTERVAL_S)


def test_the_dagger_expert_stops_replanning_where_the_student_lost_the_orbit(spec, tmp_path):
    """An untrained student flies where the target is out of reach: the expert's re-plans
    converge until then, and it stops after the two that fail; every state is labelled."""
    env = make_training_env(spec)
    student = PPOGuidance(make_model(spec, env, tmp_path), env)
    dispersed = load_experiment(None, (*TINY, "dispersions.enabled=true"))
    expert = imitation.draw_expert(dispersed, reference_optimum(spec), SEED)
    law = imitation.ExpertLabels(student, expert, [], [])
    flown = fly(make_env(spec, dispersions=True), law, seed=SEED)
    converged = [r.converged for r in expert.replans]
    assert converged[-2:] == [False, False] and all(converged[:-2]) and len(converged) > 3
    assert expert.replans[-1].time_s < flown.times[-1] - 100.0  # it stopped well before the end
    assert len(law.labels) == len(flown.times) - 1


def test_a_dagger_round_labels_every_state_of_the_students_flight(spec, tmp_path):
    """One round on one draw: a pair per control step of the student's own flight, each
    label a command inside the action range."""
    env = make_training_env(spec)
    model = make_model(spec, env, tmp_path)
    observations, labels = imitation.expert_labels(spec, model, env, [SEED], progress=False)
    student = fly(make_env(spec, dispersions=True), PPOGuidance(model, env), seed=SEED)
    assert len(observations) == len(labels) == len(student.times) - 1
    np.testing.assert_array_equal(observations[0], make_env(spec, True).reset(seed=SEED)[0])
    assert np.all(np.abs(labels) <= 1.0) and np.ptp(labels) > 0.1


def test_a_dagger_round_gives_the_same_pairs_on_one_and_two_workers(spec, tmp_path, monkeypatch):
    """Each flight depends on its seed alone: two forked workers give one process's pairs,
    in seed order, and both flights are in them. (The expert here is the nominal optimum
    flown open loop, which solves nothing, to keep the suite fast.)"""
    open_loop = reference_optimum(spec).open_loop
    monkeypatch.setattr(imitation, "draw_expert", lambda *_: open_loop)
    env = make_training_env(spec)
    model = make_model(spec, env, tmp_path)
    seeds = [SEED, SEED + 1]
    one = imitation.expert_labels(spec, model, env, seeds, progress=False, workers=1)
    two = imitation.expert_labels(spec, model, env, seeds, progress=False, workers=2)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b)
    starts = [make_env(spec, True).reset(seed=s)[0] for s in seeds]
    np.testing.assert_array_equal(one[0][0], starts[0])
    assert any(np.array_equal(row, starts[1]) for row in one[0][1:])


def test_a_warm_started_run_records_its_pairs_and_flies_the_warm_started_actor(spec, tmp_path):
    """With more critic-only steps than the run has, its final actor is the warm-started
    one: the same demonstrations and fit as :func:`imitation.warm_start` on a model of the
    same seed."""
    overrides = (*TINY, "training.imitation_critic_steps=100000")
    warm = load_experiment(None, overrides)
    run_dir, metrics = train(warm, tmp_path, overrides, progress_bar=False)
    record = json.loads((run_dir / imitation.FIGURES_FILE).read_text())
    assert (record["flights"], record["asked"], record["dagger_rounds"]) == (2, 2, 0)
    assert metrics["training"]["wall_time_s"] > record["wall_time_s"]
    env = make_training_env(warm)
    again = make_model(warm, env, tmp_path)
    figures = imitation.warm_start(warm, again, env, progress=False)
    assert figures["pairs"] == record["pairs"]
    assert not env.training  # the normaliser is frozen on the demonstrations' statistics
    trained = PPO.load(run_dir / "model.zip", device="cpu")
    for a, b in zip(
        imitation.actor_parameters(again), imitation.actor_parameters(trained), strict=True
    ):
        assert torch.equal(a.detach(), b.detach())


def _flat(table: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def test_the_default_experiment_is_the_imitation_recipe_and_ppo_alone_has_its_own_file():
    """The default experiment is issue 15's recipe; ``imaging_500km_40deg_ppo.toml`` keeps
    PPO alone (the policy shipped before it), and they differ only in these keys."""
    recipe = _flat(to_dict(load_experiment(None)))
    alone = _flat(to_dict(load_experiment(EXPERIMENTS_DIR / "imaging_500km_40deg_ppo.toml")))
    changed = {key for key in recipe if recipe[key] != alone[key]}
    assert changed == {
        "name",
        "ppo.n_timesteps",
        "ppo.n_steps",
        "ppo.learning_rate",
        "ppo.clip_range",
        "ppo.ent_coef",
        "ppo.log_std_init",
        "training.curriculum_start_scale",
        "training.eval_every_steps",
        "training.imitation_flights",
        "training.imitation_dagger_rounds",
        "training.imitation_critic_steps",
    }
    imitation = ("imitation_flights", "imitation_dagger_rounds", "imitation_dagger_flights")
    assert [recipe[f"training.{key}"] for key in imitation] == [256, 4, 32]
    assert alone["training.imitation_flights"] == 0
