"""Faulted episodes judged: target, rescue or lost, and the gap to each flight's own optimum.

A faulted episode (``[faults]`` on, :mod:`ascentgym.envs.faults`) ends in one of three
outcomes: ``target`` (inside the mission's tolerances), else ``rescue`` (the mission's
``[rescue]`` orbit), else ``lost``; a crash or an envelope violation is lost. Its own
optimum (:func:`~.own_optimum.solve_faulted_flight_optimum`) reaches an orbit the same
way. The gap to it, ``g0 Isp_last ln(m_own / m_final)``, is taken over the episodes that
reach the target where the optimum does too, and separately (the rescue gap) over those
that reach the rescue orbit where the optimum reaches only that: a law that aborts (PEG,
the closed loop) cuts off at the rescue orbit's energy, one that does not burns out on it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from ascentgym.agents.own_optimum import FlightOptimum
from ascentgym.envs.faults import NO_FAULT
from ascentgym.envs.physics.vehicle import FAULT_KINDS

#: Outcomes, best first.
OUTCOMES = ("target", "rescue", "lost")


def outcome(info: dict[str, Any]) -> str:
    """An episode's outcome from its final ``info`` (:data:`OUTCOMES`)."""
    if info["is_success"]:
        return "target"
    return "rescue" if info.get("is_rescued", False) else "lost"


def faulted_figures(
    figures: dict[str, Any], info: dict[str, Any], own: FlightOptimum | None
) -> dict[str, Any]:
    """An episode's figures with its fault, its outcome and, given its own optimum, that
    optimum's orbit, mass and the gap to it (m/s; NaN unless both reach the target; the
    rescue gap NaN unless both reach only the rescue orbit)."""
    kind = int(info["fault_kind_index"])
    out = {
        **figures,
        "outcome": outcome(info),
        "fault_kind": "none" if kind == NO_FAULT else FAULT_KINDS[kind],
        "fault_group_index": int(info["fault_group_index"]),
        "fault_time_s": float(info["fault_time_s"]),
        "fault_size": float(info["fault_size"]),
    }
    if own is not None:
        gap = own.dv_gap_mps(figures["final_mass_kg"])
        same = out["outcome"] == own.orbit  # a lost optimum has no gap: neither is taken
        out.update(
            seed=own.seed,
            fault_optimum_orbit=own.orbit,
            fault_optimum_final_mass_kg=own.final_mass_kg,
            fault_optimum_dv_gap_mps=gap if same and own.orbit == "target" else math.nan,
            fault_optimum_rescue_dv_gap_mps=gap if same and own.orbit == "rescue" else math.nan,
        )
    return out


def _rates(episodes: list[dict[str, Any]], key: str) -> dict[str, float]:
    values = [e[key] for e in episodes]
    return {f"{name}_rate": values.count(name) / len(values) for name in OUTCOMES}


def faulted_spread(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """``target_rate``, ``rescue_rate``, ``lost_rate`` (and by fault kind); with own
    optima, theirs (``optimum_*_rate``), the gap to them on the target and on the rescue
    orbit (mean, p95 and how many episodes each is over) and how often a law's outcome
    beats its optimum's (a check on the reference: the optimum's solver failed where a
    law did better)."""
    out: dict[str, Any] = {"episodes": len(episodes), **_rates(episodes, "outcome")}
    out["saved_rate"] = out["target_rate"] + out["rescue_rate"]
    kinds = sorted({e["fault_kind"] for e in episodes})
    out["by_fault"] = {
        kind: {"episodes": len(chosen), **_rates(chosen, "outcome")}
        for kind in kinds
        if (chosen := [e for e in episodes if e["fault_kind"] == kind])
    }
    if episodes and "fault_optimum_orbit" in episodes[0]:
        out.update({f"optimum_{k}": v for k, v in _rates(episodes, "fault_optimum_orbit").items()})
        for orbit, prefix in (("", "fault_optimum"), ("rescue_", "fault_optimum_rescue")):
            gaps = np.array([e.get(f"fault_optimum_{orbit}dv_gap_mps", math.nan)
                             for e in episodes])
            gaps = gaps[np.isfinite(gaps)]
            out[f"{prefix}_dv_gap_mps_mean"] = float(gaps.mean()) if gaps.size else math.nan
            out[f"{prefix}_dv_gap_mps_p95"] = (
                float(np.percentile(gaps, 95)) if gaps.size else math.nan
            )
            out[f"{prefix}_gap_episodes"] = int(gaps.size)
        out["beats_optimum_orbit"] = sum(
            OUTCOMES.index(e["outcome"]) < OUTCOMES.index(e["fault_optimum_orbit"])
            for e in episodes
        )
    return out


def faulted_table(results: dict[str, dict[str, Any]]) -> str:
    """Markdown table of each law's faulted episodes: target, rescue and lost rates, the
    gap to each flight's own optimum, and the optimum's own rates."""
    head = (
        "| law | faulted episodes | target | rescue | lost | gap to own optimum, mean / p95 "
        "(m/s, over n) | on the rescue orbit | own optimum: target / rescue / lost |"
    )
    rows = [head, "|---" * 8 + "|"]
    for name, figures in results.items():
        s = figures.get("faulted")
        if s is None:
            continue
        gap, rescue_gap, optimum = "—", "—", "—"
        if "fault_optimum_dv_gap_mps_mean" in s:
            gap, rescue_gap = (
                f"{s[f'{p}_dv_gap_mps_mean']:.1f} / {s[f'{p}_dv_gap_mps_p95']:.1f} "
                f"(n = {s[f'{p}_gap_episodes']})" if s[f"{p}_gap_episodes"] else "—"
                for p in ("fault_optimum", "fault_optimum_rescue")
            )
            optimum = " / ".join(f"{s[f'optimum_{o}_rate']:.1%}" for o in OUTCOMES)
        rows.append(
            f"| {name} | {s['episodes']} | {s['target_rate']:.1%} | {s['rescue_rate']:.1%} | "
            f"{s['lost_rate']:.1%} | {gap} | {rescue_gap} | {optimum} |"
        )
    return "\n".join(rows)
