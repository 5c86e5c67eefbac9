"""Experiment files: vehicle + mission + environment + reward + dispersions + faults + PPO
training.

An experiment is a TOML file under ``experiments/``. ``vehicle`` and ``mission`` are
either paths (relative to the experiment file, then to the packaged ``experiments/``
folder) or inline tables. :func:`load_experiment` applies ``--set key.sub=value``
overrides before validation, and every error names the file, the key and the reason.
The schema itself is :mod:`ascentgym.envs.physics.schema`; the vehicle and mission specs
are in :mod:`ascentgym.envs.physics.specs`.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Literal

from ascentgym.experiments import DEFAULT_EXPERIMENT, EXPERIMENTS_DIR

from .physics.checks import mission_problems, vehicle_mission_problems, vehicle_problems
from .physics.schema import ConfigError, bounded, build, read_toml
from .physics.specs import MissionSpec, VehicleSpec

#: Shortest guidance step, s: a launcher's attitude loop closes at some 10-100 Hz, and a
#: 1200-s episode at 0.01 s is already 1.2e5 steps (at 1e-7 s it would be 1.2e10).
MIN_CONTROL_STEP_S = 0.01
_CONTROL_STEP = (
    "a guidance step below 0.01 s is faster than attitude control, and an episode would "
    "take too many steps to end"
)
#: Shortest integrator sub-step, s: RK4 at 1 s already holds Kepler energy to 1e-9, and
#: below 1e-3 s the round-off of t + h on a 1e3-s timeline grows past the truncation error.
MIN_SUBSTEP_S = 1e-3
_SUBSTEP = "below 1e-3 s the RK4 round-off outgrows its truncation error and an episode hangs"
#: Seeds: numpy's legacy ``np.random.seed`` (which stable-baselines3 calls) takes
#: [0, 2^32 - 1], and copy ``i`` of a batch is seeded ``seed + i``.
MAX_SEED = 2**32 - 1


@dataclass(frozen=True)
class EnvSpec:
    """Environment settings (the action mapping, control step and integration)."""

    #: One env step = one guidance decision of this length, s.
    control_step_s: float = field(
        default=1.0, metadata=bounded(ge=MIN_CONTROL_STEP_S, le=60.0, doc=_CONTROL_STEP)
    )
    #: Longest integrator sub-step inside a control step, s (events split it further).
    substep_s: float = field(
        default=1.0, metadata=bounded(ge=MIN_SUBSTEP_S, le=60.0, doc=_SUBSTEP)
    )
    integrator: Literal["rk4", "rk_gill"] = "rk4"
    #: What the pitch action is measured from: the local horizontal, or the air-relative
    #: velocity (the action is then an angle-of-attack command, pitch = gamma_air + alpha,
    #: clipped to +-pitch_limit_deg above the horizontal).
    pitch_reference: Literal["horizontal", "air_velocity"] = "horizontal"
    #: With ``air_velocity``: the pitch is clipped to +-this above the horizontal. Above
    #: 90 the vehicle may lean back past the vertical, so that at the end of the vertical
    #: rise (gamma_air = 90 deg) a positive angle of attack is not a dead zone of the
    #: action (no change, so no gradient), deg.
    pitch_limit_deg: float = field(default=90.0, metadata=bounded(ge=90.0, le=180.0))
    #: The action [-1, 1] maps linearly onto [pitch_min_deg, pitch_max_deg] from the reference.
    pitch_min_deg: float = field(default=-60.0, metadata=bounded(ge=-90.0, le=90.0))
    pitch_max_deg: float = field(default=90.0, metadata=bounded(ge=-90.0, le=90.0))
    #: Largest pitch change per second (0: no limit), deg/s.
    max_pitch_rate_deg_s: float = field(default=0.0, metadata=bounded(ge=0.0))
    #: Load relief: the angle of attack of each command (pitch - gamma_air) is clipped to
    #: +-(this / q), q the dynamic pressure at the start of the step, so q |alpha| stays
    #: below it (0: no limit), kPa deg.
    max_q_alpha_kpa_deg: float = field(default=0.0, metadata=bounded(ge=0.0))
    #: Add a second action: a yaw offset in [-max_yaw_offset_deg, +max_yaw_offset_deg].
    yaw_action: bool = False
    max_yaw_offset_deg: float = field(default=10.0, metadata=bounded(gt=0.0, le=90.0))
    #: Limit of the plane-keeping yaw rule, deg.
    max_yaw_rule_deg: float = field(default=30.0, metadata=bounded(gt=0.0, le=90.0))
    #: How the batched env steps its copies: ``numpy`` (the reference), ``jax`` (the whole
    #: step compiled into one program, the ``fused`` extra) or ``auto`` (the faster one
    #: measured: jax from 256 copies if installed, else numpy with a one-line notice;
    #: numpy below). The single env always steps with floats.
    backend: Literal["auto", "numpy", "jax"] = "auto"
    #: Append thrust / mass (in g0) to the observation, what a flight computer's
    #: accelerometer senses of the engine, so a dispersed thrust or Isp is observable
    #: (``envs.spaces.THRUST_ACCELERATION_NAMES``). Off: today's observation.
    observe_thrust_acceleration: bool = False

    def check(self) -> list[tuple[str, str]]:
        if self.pitch_max_deg <= self.pitch_min_deg:
            return [("pitch_max_deg", "must be above pitch_min_deg")]
        return []


@dataclass(frozen=True)
class RewardSpec:
    """Terminal reward: mass kept minus orbit error, with optional potential-based shaping.

    ``r_T = w_m (m_f - m_dry) / m_prop,last - w_o (e_p + e_a + e_i) / 3`` with
    ``e = min(|error| / tolerance, cap)`` (``orbit_error_scale = "linear"``) or
    ``e = ln(1 + min(|error| / tolerance, cap))`` (``"log"``: graded from a crash down to
    the tolerance, so a learner sees progress at every scale), the tolerances of the mission
    file, each ratio less ``orbit_error_deadband`` / scale (floored at 0); a crash or an envelope
    violation adds ``-crash_penalty``, a burnout short of the target energy
    ``-burnout_penalty``. With ``mass_credit = "near_orbit"`` the mass term is
    scaled by ``exp(-(r_p + r_a + r_i) / 3)``, the ``r`` the capped linear error ratios
    (less the same dead band), so it pays only near the target orbit. Shaping adds
    ``w_s (Phi(s') - Phi(s))`` each step, ``Phi`` = minus the relative specific-energy
    deficit to the target. Ng et al. (1999) prove such a term leaves the optimal policy
    unchanged when it is ``gamma Phi(s') - Phi(s)`` with the learner's discount; the env
    does not know that discount, and without it a learner with ``gamma < 1`` also sees
    ``(1 - gamma) sum_t gamma^(t-1) Phi(s_t)``, a small premium (``Phi <= 0``) on gaining
    energy early, at most ``(1 - gamma)`` per step.
    """

    final_mass_weight: float = field(default=1.0, metadata=bounded(ge=0.0))
    orbit_error_weight: float = field(default=1.0, metadata=bounded(ge=0.0))
    #: Orbit-error terms are capped at this many tolerances each (keeps returns bounded).
    orbit_error_cap: float = field(default=100.0, metadata=bounded(gt=0.0))
    orbit_error_scale: Literal["linear", "log"] = "linear"
    #: Errors up to this many of the mission file's tolerances cost nothing: each ratio
    #: ``r`` of the error term and of the mass credit becomes ``max(r - d / s, 0)``, ``s``
    #: the curriculum's tolerance scale (the curriculum widens the tolerances, not the
    #: band). Inside the band only the mass is rewarded, as the mission judges a flight (any
    #: orbit inside the tolerances is a hit); 0 rewards precision all the way down.
    orbit_error_deadband: float = field(default=0.0, metadata=bounded(ge=0.0, lt=1.0))
    #: "always": the mass term as written; "near_orbit": times exp(-mean of the linear
    #: error ratios), so mass kept by cutting off on a wrong orbit earns nothing.
    mass_credit: Literal["always", "near_orbit"] = "always"
    #: With ``near_orbit``: the credit's error ratios are taken against the tolerances
    #: times ``max(curriculum scale, mass_credit_scale)``, so the mass term keeps paying
    #: near (not only inside) the orbit when the curriculum has shrunk the tolerances.
    mass_credit_scale: float = field(default=1.0, metadata=bounded(ge=1.0))
    crash_penalty: float = field(default=10.0, metadata=bounded(ge=0.0))
    #: Paid when the last stage burns out short of the target energy (no cutoff, no
    #: crash): without it such a flight is graded by its orbit errors alone, and a low
    #: near-circular orbit can score better than an eccentric one of the target's energy.
    burnout_penalty: float = field(default=0.0, metadata=bounded(ge=0.0))
    shaping_weight: float = field(default=0.0, metadata=bounded(ge=0.0))
    #: Dynamic-pressure and heat-flux limits: "terminate" ends the flight at a violation
    #: (a failure: ``-crash_penalty``); "penalize" flies on and charges every step
    #: ``envelope_weight`` x the relative excess, ``max(q / q_max - 1, 0)`` plus the same
    #: for the heat flux (a cost, as in constrained RL), up to ``envelope_breakup`` x a
    #: limit, where the vehicle breaks up (a failure). Either way a flight that ever
    #: exceeded a limit is no success.
    envelope: Literal["terminate", "penalize"] = "terminate"
    envelope_weight: float = field(default=1.0, metadata=bounded(ge=0.0))
    envelope_breakup: float = field(default=1.5, metadata=bounded(ge=1.0))


@dataclass(frozen=True)
class DispersionSpec:
    """One-sigma dispersions, drawn per episode from the env's seeded ``np_random``."""

    enabled: bool = False
    thrust_sigma: float = field(default=0.01, metadata=bounded(ge=0.0, lt=0.5))
    isp_sigma: float = field(default=0.005, metadata=bounded(ge=0.0, lt=0.5))
    dry_mass_sigma: float = field(default=0.01, metadata=bounded(ge=0.0, lt=0.5))
    drag_sigma: float = field(default=0.05, metadata=bounded(ge=0.0, lt=0.5))
    density_sigma: float = field(default=0.05, metadata=bounded(ge=0.0, lt=0.5))
    #: Scale of a random wind profile: speed ~ |N(0, wind_speed_sigma_mps)| at every level.
    wind_speed_sigma_mps: float = field(default=10.0, metadata=bounded(ge=0.0))


@dataclass(frozen=True)
class FaultSpec:
    """Faults, at most one per flight, drawn per episode from the env's seeded
    ``np_random`` after the dispersions (so they combine with them); off by default.

    A flight draws a fault of each kind with its probability (their sum at most 1): a
    ``thrust_loss`` of a stage or booster group at a uniform time of its burn inside the
    window, of a size uniform in [``thrust_loss_min``, ``thrust_loss_max``] (the fraction
    of thrust lost, 1 all); a booster group that does not ignite (``no_ignition``: its
    ignition in the window); a ``late_separation`` of a group that separates in the
    window (not the last stage), by a delay uniform in (0, ``late_separation_max_s``] s.
    The group is drawn uniformly among those the kind can strike in the window.
    """

    enabled: bool = False
    thrust_loss_probability: float = field(default=0.6, metadata=bounded(ge=0.0, le=1.0))
    no_ignition_probability: float = field(default=0.2, metadata=bounded(ge=0.0, le=1.0))
    late_separation_probability: float = field(default=0.2, metadata=bounded(ge=0.0, le=1.0))
    #: The faults strike between these times after lift-off (release), s.
    window_start_s: float = field(default=0.0, metadata=bounded(ge=0.0))
    window_end_s: float = field(default=600.0, metadata=bounded(gt=0.0))
    thrust_loss_min: float = field(default=0.2, metadata=bounded(gt=0.0, le=1.0))
    thrust_loss_max: float = field(default=1.0, metadata=bounded(gt=0.0, le=1.0))
    late_separation_max_s: float = field(default=10.0, metadata=bounded(gt=0.0, le=600.0))

    @property
    def probabilities(self) -> tuple[float, float, float]:
        """Per flight, in the order of :data:`~.physics.vehicle.FAULT_KINDS`."""
        return (
            self.thrust_loss_probability,
            self.no_ignition_probability,
            self.late_separation_probability,
        )

    def check(self) -> list[tuple[str, str]]:
        if sum(self.probabilities) > 1.0 + 1e-12:
            return [("late_separation_probability", "the three probabilities are of one "
                     f"fault per flight: their sum {sum(self.probabilities):.6g} is above 1")]
        if self.window_end_s <= self.window_start_s:
            return [("window_end_s", "must be after window_start_s")]
        if self.thrust_loss_max < self.thrust_loss_min:
            return [("thrust_loss_max", "must be at least thrust_loss_min")]
        return []


@dataclass(frozen=True)
class PPOSpec:
    """PPO hyperparameters, under rl-zoo3's names (``n_envs``, ``n_timesteps``,
    ``normalize`` and the keyword arguments of stable-baselines3's ``PPO``).

    ``net_arch`` is the hidden layers of both the policy and the value network;
    ``activation_fn`` is a ``torch.nn`` activation name; ``normalize`` wraps the env in
    ``VecNormalize`` (observations; rewards too with ``normalize_reward``).
    """

    n_envs: int = field(default=16, metadata=bounded(ge=1, le=4096))
    n_timesteps: int = field(default=1_000_000, metadata=bounded(ge=1))
    normalize: bool = True
    normalize_reward: bool = False
    n_steps: int = field(default=256, metadata=bounded(ge=2))
    batch_size: int = field(default=1024, metadata=bounded(ge=2))
    n_epochs: int = field(default=10, metadata=bounded(ge=1))
    gamma: float = field(default=0.999, metadata=bounded(gt=0.0, le=1.0))
    gae_lambda: float = field(default=0.95, metadata=bounded(ge=0.0, le=1.0))
    learning_rate: float = field(default=3e-4, metadata=bounded(gt=0.0, lt=1.0))
    #: "linear": the rate falls linearly to 0 over the run (rl-zoo3's ``lin_<rate>``).
    learning_rate_schedule: Literal["constant", "linear"] = "constant"
    clip_range: float = field(default=0.2, metadata=bounded(gt=0.0, lt=1.0))
    ent_coef: float = field(default=0.0, metadata=bounded(ge=0.0))
    vf_coef: float = field(default=0.5, metadata=bounded(ge=0.0))
    max_grad_norm: float = field(default=0.5, metadata=bounded(gt=0.0))
    target_kl: float = field(default=0.0, metadata=bounded(ge=0.0))  # 0: no early stop
    log_std_init: float = field(default=-1.0, metadata=bounded(ge=-10.0, le=2.0))
    #: Generalised state-dependent exploration (Raffin et al., 2022): noise that is a
    #: function of the state, redrawn every ``sde_sample_freq`` steps (-1: once per
    #: rollout), so exploration is smooth along a trajectory instead of white.
    use_sde: bool = False
    sde_sample_freq: int = field(default=-1, metadata=bounded(ge=-1))
    net_arch: tuple[int, ...] = (64, 64)
    #: Memory: the policy sees its last this many observations (SB3's ``VecFrameStack``,
    #: oldest first); 1: the current one only.
    frame_stack: int = field(default=1, metadata=bounded(ge=1, le=16))
    activation_fn: Literal["tanh", "relu", "elu"] = "tanh"

    def check(self) -> list[tuple[str, str]]:
        problems = []
        if (self.n_envs * self.n_steps) % self.batch_size:
            problems.append(("batch_size", "must divide n_envs * n_steps"))
        if any(width < 1 for width in self.net_arch):
            problems.append(("net_arch", "layer widths must be positive"))
        return problems


@dataclass(frozen=True)
class TrainingSpec:
    """How a PPO run is driven: checkpoints, threads and the terminal-tolerance curriculum.

    The curriculum widens the reward's orbit tolerances by a factor that starts at
    ``curriculum_start_scale`` and falls to 1. With ``curriculum = "schedule"`` it falls
    geometrically over the first ``curriculum_fraction`` of the run. With ``"success"``
    (an automatic curriculum) it shrinks by ``curriculum_shrink`` after each rollout whose
    finished episodes reach the widened tolerances at least ``curriculum_success_rate``
    of the time, so the tolerances tighten only as fast as the policy follows. Success is
    always judged at the mission's own tolerances.
    """

    checkpoint_every_steps: int = field(default=100_000, metadata=bounded(ge=1))
    #: Train under the ``[dispersions]`` sigmas (domain randomisation) even when the
    #: experiment's env is nominal (``dispersions.enabled = false``): only the training
    #: copies draw them; the nominal evaluations stay nominal.
    dispersions: bool = False
    #: Train under the ``[faults]`` table's draws even when the experiment's env has them
    #: off (``faults.enabled = false``): the PPO phase's training copies, and the
    #: selection's dispersed flights (``eval_episodes``), draw them; the nominal
    #: evaluation, the imitation warm start and reference-started episodes (which fly
    #: the unfaulted optimum's flight) stay unfaulted.
    faults: bool = False
    #: Fly the nominal mission deterministically this often and keep the best model
    #: (``best/``, ``evaluations.csv``); 0: never.
    eval_every_steps: int = field(default=0, metadata=bounded(ge=0))
    #: With ``eval_every_steps``: also fly this many dispersed episodes from the pad at
    #: each evaluation, on seeds of their own (``agents.best_model.SELECTION_SEED`` + k),
    #: and keep as best the model with the highest dispersed score among those inside the
    #: tolerances on the nominal flight; 0: the nominal flight alone picks it.
    eval_episodes: int = field(default=0, metadata=bounded(ge=0, le=4096))
    torch_threads: int = field(default=1, metadata=bounded(ge=1, le=64))
    curriculum_start_scale: float = field(default=1.0, metadata=bounded(ge=1.0))
    curriculum_fraction: float = field(default=0.5, metadata=bounded(gt=0.0, le=1.0))
    curriculum: Literal["schedule", "success"] = "schedule"
    curriculum_success_rate: float = field(default=0.5, metadata=bounded(gt=0.0, le=1.0))
    curriculum_shrink: float = field(default=0.95, metadata=bounded(gt=0.0, lt=1.0))
    #: Reference state initialisation: this fraction of the training episodes starts from
    #: the Euler-Lagrange optimum's own flight at a whole control step drawn uniformly from
    #: [0, ``reference_start_max_s``] s instead of the pad (the nominal vehicle, no wind).
    #: Evaluation always starts from the pad. 0: off.
    reference_start_fraction: float = field(default=0.0, metadata=bounded(ge=0.0, lt=1.0))
    reference_start_max_s: float = field(default=100.0, metadata=bounded(gt=0.0))
    #: The reference-start fraction falls linearly to 0 over this fraction of the run, so
    #: the policy is weaned off the optimum's states (a random annealing jump start,
    #: Jiang et al. 2024); 0: it stays constant.
    reference_start_anneal_fraction: float = field(default=0.0, metadata=bounded(ge=0.0, le=1.0))
    #: Imitation warm start (:mod:`ascentgym.agents.imitation`): before PPO the actor is
    #: fitted to the own optima of this many dispersed draws, flown open loop, in
    #: ``imitation_epochs`` passes; 0: off (PPO starts from a random policy).
    imitation_flights: int = field(default=0, metadata=bounded(ge=0, le=4096))
    imitation_epochs: int = field(default=100, metadata=bounded(ge=1, le=10_000))
    #: DAgger rounds after the demonstrations: each flies the cloned policy on
    #: ``imitation_dagger_flights`` new draws, labels every state it visits with the
    #: closed-loop optimum's command and refits on all pairs so far; 0: none.
    imitation_dagger_rounds: int = field(default=0, metadata=bounded(ge=0, le=100))
    imitation_dagger_flights: int = field(default=32, metadata=bounded(ge=1, le=4096))
    #: With an imitation warm start: for this many first env steps PPO trains only the
    #: value function (the cloned actor is frozen).
    imitation_critic_steps: int = field(default=0, metadata=bounded(ge=0))


#: The tables of an experiment whose keys ``ascentgym tune`` may search over.
SEARCHABLE_TABLES = {"ppo": PPOSpec, "reward": RewardSpec, "training": TrainingSpec}


@dataclass(frozen=True)
class SearchDimensionSpec:
    """One dimension of ``ascentgym tune``'s search space, an entry of ``[[search]]``.

    ``key`` is a key of ``[ppo]``, ``[reward]`` or ``[training]`` (``"ppo.learning_rate"``).
    Either ``low`` and ``high`` (uniform, log-uniform with ``log``, whole numbers with
    ``integer``) or ``choices`` (categorical).
    """

    key: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    integer: bool = False
    choices: tuple[Any, ...] = ()

    def check(self) -> list[tuple[str, str]]:
        table, _, name = self.key.partition(".")
        if table not in SEARCHABLE_TABLES or "." in name:
            tables = sorted(SEARCHABLE_TABLES)
            return [("key", f"must be a key of one of the tables {tables}, got {self.key!r}")]
        known = {f.name for f in fields(SEARCHABLE_TABLES[table])}
        if name not in known:
            names = ", ".join(sorted(known))
            return [("key", f"[{table}] has no key {name!r} (known keys: {names})")]
        ranged = self.low is not None or self.high is not None
        if ranged == bool(self.choices):
            return [("choices", "give either low and high, or choices")]
        if ranged and (self.low is None or self.high is None or not self.low < self.high):
            return [("high", f"a range needs low < high, got {self.low} and {self.high}")]
        if self.log and ranged and self.low <= 0:
            return [("low", f"a log range needs low > 0, got {self.low}")]
        return []


@dataclass(frozen=True)
class ExperimentSpec:
    """A whole experiment; ``vehicle`` and ``mission`` are resolved into specs on load."""

    name: str
    vehicle: VehicleSpec
    mission: MissionSpec
    #: Drives every random number of a run (copy i of a batch: seed + i).
    seed: int = field(
        default=0,
        metadata=bounded(ge=0, le=MAX_SEED, doc="numpy and torch seeds are in [0, 2^32 - 1]"),
    )
    env: EnvSpec = EnvSpec()
    reward: RewardSpec = RewardSpec()
    dispersions: DispersionSpec = DispersionSpec()
    faults: FaultSpec = FaultSpec()
    ppo: PPOSpec = PPOSpec()
    training: TrainingSpec = TrainingSpec()
    #: The search space of ``ascentgym tune`` (``[[search]]`` tables); unused by training.
    search: tuple[SearchDimensionSpec, ...] = ()
    description: str = ""

    def drawing(
        self, dispersions: bool | None = None, faults: bool | None = None
    ) -> ExperimentSpec:
        """This experiment with its ``[dispersions]`` and ``[faults]`` draws switched on
        or off (``None``: as they are)."""
        spec = self
        if dispersions is not None:
            spec = replace(spec, dispersions=replace(spec.dispersions, enabled=dispersions))
        if faults is not None:
            spec = replace(spec, faults=replace(spec.faults, enabled=faults))
        return spec

    def check(self) -> list[tuple[str, str]]:
        if self.seed + self.ppo.n_envs - 1 > MAX_SEED:
            return [("seed", f"copy i is seeded seed + i, and seed + n_envs - 1 = "
                     f"{self.seed + self.ppo.n_envs - 1} is above 2^32 - 1, the largest "
                     "seed numpy accepts")]
        return []


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"env.control_step_s=0.5"`` -> (["env", "control_step_s"], 0.5); values are TOML,
    and a bare word is taken as a string."""
    if "=" not in text:
        raise ConfigError("--set", text, "expected key.sub=value")
    key, raw = text.split("=", 1)
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key.strip().split("."), value


def apply_overrides(raw: dict[str, Any], overrides: list[str] | tuple[str, ...]) -> None:
    """Set every ``key.sub=value`` of ``overrides`` in the raw TOML data ``raw``, in place."""
    for text in overrides:
        keys, value = parse_override(text)
        node = raw
        for key in keys[:-1]:
            node = node.setdefault(key, {})
            if not isinstance(node, dict):
                raise ConfigError("--set", text, f"{key} is not a table")
        node[keys[-1]] = value


def resolve_data_file(reference: str, relative_to: Path | None) -> Path:
    """A vehicle/mission path: relative to the experiment's folder, else to the package's."""
    candidates = [Path(reference)]
    if relative_to is not None:
        candidates.insert(0, relative_to / reference)
    candidates.append(EXPERIMENTS_DIR / reference)
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise ConfigError(str(relative_to or "."), reference, "data file not found")


def load_experiment(
    path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()
) -> ExperimentSpec:
    """Read an experiment file (default: the packaged imaging mission) with overrides."""
    path = Path(path) if path is not None else DEFAULT_EXPERIMENT
    raw = read_toml(path)
    return experiment_from_dict(raw, str(path), path.parent, overrides)


def experiment_from_dict(
    raw: dict[str, Any],
    source: str,
    folder: Path | None = None,
    overrides: list[str] | tuple[str, ...] = (),
) -> ExperimentSpec:
    """Build an experiment from already-read data (``source`` names it in errors)."""
    raw = copy.deepcopy(raw)
    sources = {}
    for part in ("vehicle", "mission"):
        value = raw.get(part)
        if isinstance(value, str):
            file = resolve_data_file(value, folder)
            raw[part] = read_toml(file)
            sources[part] = str(file)
    # The files as written are checked first, so their errors name the file; values that
    # only an override makes wrong are then reported against "--set".
    spec = _build_experiment(copy.deepcopy(raw), source, sources)
    if not overrides:
        return spec
    apply_overrides(raw, overrides)
    return _build_experiment(raw, "--set " + " ".join(overrides), {})


def _build_experiment(raw: dict[str, Any], source: str, sources: dict[str, str]) -> ExperimentSpec:
    """Validate ``raw`` (vehicle and mission inlined); ``sources`` names the file each part
    came from, so its errors are reported against that file with the file's own keys."""
    for part, cls in (("vehicle", VehicleSpec), ("mission", MissionSpec)):
        if part not in raw:
            raise ConfigError(source, part, "required key is missing")
        where = sources.get(part, source)
        prefix = "" if part in sources else part
        raw[part] = built = build(cls, raw[part], where, prefix)
        checks = vehicle_problems if part == "vehicle" else mission_problems
        for key, reason in checks(built):
            raise ConfigError(where, f"{prefix}.{key}" if prefix else key, reason)
    spec = build(ExperimentSpec, raw, source)
    problems = vehicle_mission_problems(spec.vehicle, spec.mission, spec.env.control_step_s)
    for part, found in zip(("vehicle", "mission"), problems, strict=True):
        for key, reason in found:
            if part in sources:
                raise ConfigError(sources[part], key, f"{reason} (with {source})")
            raise ConfigError(source, f"{part}.{key}", reason)
    return spec
