"""The faulted-flight picture: each law's trajectory after a fault, with the optimum's.

:func:`picture_cases` picks, among an evaluation's faulted episodes, one whose own optimum
can only reach the rescue orbit and one that a thrust loss of at least half leaves on the
target; :func:`faulted_flights_figure` flies every law on those seeds (the same draws as
in the evaluation), solves each flight's faulted optimum again for its trajectory
(:func:`~ascentgym.baselines.optimal.faulted.faulted_optimum`) and draws altitude and
speed against time from shortly before the fault: the laws in colour, the optimum black
and dashed, the target and rescue altitudes dotted.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from ascentgym.agents.own_optimum import faulted_flight_solution
from ascentgym.agents.plots import LAW_COLOURS, OPTIMUM_STYLE, altitude_label, target_altitude_m
from ascentgym.baselines.guidance.policy import FlightRecord, GuidancePolicy, fly
from ascentgym.envs.config import ExperimentSpec

#: The picture starts this long before the fault, s.
BEFORE_FAULT_S = 20.0


def picture_cases(episodes: list[dict[str, Any]]) -> list[int]:
    """Seeds of at most two faulted episodes (figures of :func:`~.faulted.faulted_figures`
    with their own optima): the first whose optimum reaches only the rescue orbit, the
    first whose thrust loss of at least half leaves the optimum on the target."""
    picks = [
        next((e["seed"] for e in episodes if e.get("fault_optimum_orbit") == "rescue"), None),
        next(
            (e["seed"] for e in episodes
             if e.get("fault_optimum_orbit") == "target" and e["fault_kind"] == "thrust_loss"
             and e["fault_size"] >= 0.5),
            None,
        ),
    ]
    return [seed for seed in picks if seed is not None]


def faulted_flights_figure(
    spec: ExperimentSpec,
    laws: dict[str, GuidancePolicy],
    reference: Any,
    seeds: list[int],
    path: Path,
) -> Path:
    """Fly ``laws`` on the faulted episodes ``seeds`` of ``spec`` (faults on), solve their
    optima from ``reference`` (the evaluation's :class:`~.evaluate.Reference`) and draw
    them into ``path``."""

    from ascentgym.agents.evaluate import make_env

    spec = spec.drawing(faults=True)
    env = make_env(spec)
    cases = []
    for seed in seeds:
        fault, optimum, _, _ = faulted_flight_solution(
            reference.shooting, spec, reference.scenario, seed
        )
        records = {name: fly(env, law, seed=seed) for name, law in laws.items()}
        cases.append((seed, fault, optimum, records))
    return _draw(cases, reference.scenario, path)


def _draw(cases: list[tuple], scenario: Any, path: Path) -> Path:
    """Altitude (top) and speed (bottom) against time, a column per case."""
    figure, axes = plt.subplots(2, len(cases), figsize=(6.5 * len(cases), 8), squeeze=False)
    target_km = scenario.target_perigee_altitude_m / 1e3
    rescue = scenario.mission_spec.rescue
    for column, (seed, fault, optimum, records) in enumerate(cases):
        ax_alt, ax_speed = axes[0, column], axes[1, column]
        start = max(fault.time_s - BEFORE_FAULT_S, 0.0)
        for k, (name, record) in enumerate(records.items()):
            _plot(ax_alt, ax_speed, record.times, record.states, start, scenario,
                  color=LAW_COLOURS[k % len(LAW_COLOURS)], linewidth=1.5,
                  label=f"{name}: {_outcome(record)}")
        if optimum.solution is not None:
            solution = optimum.solution
            _plot(ax_alt, ax_speed, solution.times_s, solution.states, start, scenario,
                  label=f"optimum from the fault: {optimum.orbit}, "
                  f"{optimum.final_mass_kg:.1f} kg", **OPTIMUM_STYLE)
        ax_alt.axhline(target_km, color="grey", linestyle=":", label="target altitude")
        if rescue is not None:
            ax_alt.axhline(rescue.altitude_km, color="tab:olive", linestyle=":",
                           label="rescue altitude")
        for ax in (ax_alt, ax_speed):
            ax.axvline(fault.time_s, color="tab:red", alpha=0.4, linewidth=4)
            ax.grid(alpha=0.3)
        group = scenario.vehicle.groups[fault.group].name
        size = f"{fault.size:.0%} of its thrust lost" if fault.kind == "thrust_loss" else (
            f"{fault.size:.1f} s late" if fault.kind == "late_separation" else "not ignited")
        ax_alt.set_title(f"seed {seed}: {fault.kind} of {group} at {fault.time_s:.1f} s "
                         f"({size})", fontsize=10)
        ax_alt.set(ylabel=altitude_label(scenario))
        ax_alt.set_ylim(bottom=0.0, top=1.15 * target_km)
        ax_speed.set(xlabel="time (s)", ylabel="inertial speed (km/s)")
        ax_alt.legend(fontsize=7, loc="upper left")
    figure.suptitle(f"{scenario.name}: flights after a fault (red band),\neach law and the "
                    "optimum from the state at the fault")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def _plot(ax_alt, ax_speed, times, states, start_s, scenario, **style) -> None:
    shown = np.asarray(times) >= start_s
    times, states = np.asarray(times)[shown], np.asarray(states)[shown]
    ax_alt.plot(times, target_altitude_m(scenario, states) / 1e3, **style)
    style.pop("label", None)
    ax_speed.plot(times, np.linalg.norm(states[:, 3:6], axis=1) / 1e3, **style)


def _outcome(record: FlightRecord) -> str:
    from ascentgym.agents.faulted import outcome

    info = record.info
    orbit = (f"{info['perigee_altitude_m'] / 1e3:.0f} x {info['apogee_altitude_m'] / 1e3:.0f} km"
             if info["perigee_altitude_m"] > 0 else "suborbital")
    return f"{outcome(info)} ({orbit}, {info['final_mass_kg']:.1f} kg)"
