"""Runtime vehicle model: propulsive groups, their timeline, masses and back-pressure thrust.

Built from a :class:`~ascentgym.envs.physics.specs.VehicleSpec` (and optional dispersion
scales). A *group* is a core stage or a group of identical strap-on boosters; totals are
per group. All times are seconds after lift-off (or release, for an air launch).

* Thrust of a burning group: ``T = s_I s_T f(tau) T_vac - p A_e`` (floored at zero), with
  ``f`` the thrust-table fraction at ``tau`` s after ignition (1 without a table).
* Mass flow: ``mdot = s_T f(tau) T_vac / (g0 Isp_vac)``: back-pressure changes thrust,
  not flow (Sutton & Biblarz, *Rocket Propulsion Elements*, 9th ed., eq. 3-30).
* The burn time follows from the propellant mass, so burnout and staging times are known
  exactly before flight and the integrator steps onto them.
* A :class:`Fault` (drawn per flight by the environment, like a dispersion) changes one
  group's timeline before flight: a thrust loss scales its thrust and flow from the
  strike on (a partial loss burns longer; a total one ends the burn, the unburnt
  propellant staying on board until the group separates), a group that does not ignite
  is a total loss at ignition, and a late separation carries the spent group longer (a
  stage delays every later ignition). The flight computer senses a group's burnout and
  separates it after the group's separation delay, as at a nominal burnout; under a
  fault the first stage goes only once its boosters have gone.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from .constants import G0
from .specs import EngineSpec, VehicleSpec


@dataclass(frozen=True)
class Dispersion:
    """Multiplicative scales of one flight (1 = nominal), drawn by the environment.

    ``thrust`` scales vacuum thrust and mass flow together (same Isp, shorter burn);
    ``isp`` scales thrust at fixed mass flow; ``dry_mass`` scales every dry mass.
    Per-group tuples are in :attr:`VehicleModel.groups` order (empty = all nominal).
    """

    thrust: tuple[float, ...] = ()
    isp: tuple[float, ...] = ()
    dry_mass: float = 1.0
    drag: float = 1.0
    density: float = 1.0


#: The fault kinds, in the order of the ``[faults]`` probabilities.
FAULT_KINDS = ("thrust_loss", "no_ignition", "late_separation")


@dataclass(frozen=True)
class Fault:
    """One fault of one flight: ``kind`` (:data:`FAULT_KINDS`) of the group ``group``
    (index into :attr:`VehicleModel.groups`) at ``time_s`` (s after lift-off: the strike
    of a thrust loss, the ignition of a group that does not ignite, the nominal separation
    of a late one) and of ``size``: the fraction of thrust lost (1: all), or the
    separation's delay (s)."""

    kind: str
    group: int
    time_s: float
    size: float


@dataclass(frozen=True)
class PropulsiveGroup:
    """One core stage or booster group, with totals over its ``count`` engines (SI).

    The last stage's ``separation_time_s`` is infinite: it stays with the payload."""

    name: str
    is_stage: bool
    count: int
    thrust_vac_n: float
    mass_flow_kg_s: float
    isp_vac_s: float
    nozzle_exit_area_m2: float
    dry_mass_kg: float
    propellant_kg: float
    ignition_time_s: float
    burn_time_s: float
    separation_time_s: float
    table_time_s: np.ndarray | None = field(default=None, repr=False)
    table_fraction: np.ndarray | None = field(default=None, repr=False)
    #: A thrust loss: from this time on (s after lift-off; inf: none) thrust and mass flow
    #: are ``fault_thrust_scale`` times ``thrust_vac_n`` and ``mass_flow_kg_s``.
    fault_time_s: float = math.inf
    fault_thrust_scale: float = 1.0

    def after_fault(self) -> PropulsiveGroup:
        """The group as it flies after its thrust loss (itself without one)."""
        if not math.isfinite(self.fault_time_s):
            return self
        return replace(
            self,
            thrust_vac_n=self.thrust_vac_n * self.fault_thrust_scale,
            mass_flow_kg_s=self.mass_flow_kg_s * self.fault_thrust_scale,
            fault_time_s=math.inf,
            fault_thrust_scale=1.0,
        )

    @property
    def burnout_time_s(self) -> float:
        return self.ignition_time_s + self.burn_time_s

    def thrust_fraction(self, tau_s: float) -> float:
        """Thrust-table fraction ``tau_s`` after ignition (1 without a table)."""
        if self.table_time_s is None:
            return 1.0
        return float(np.interp(tau_s, self.table_time_s, self.table_fraction))


@dataclass(frozen=True)
class VehicleModel:
    """The vehicle as flown: groups with their timeline, fairing, payload and aero data."""

    name: str
    groups: tuple[PropulsiveGroup, ...]
    payload_mass_kg: float
    fairing_mass_kg: float
    fairing_jettison_altitude_m: float  #: inf when the fairing goes at a time
    fairing_jettison_time_s: float  #: inf when the fairing goes at an altitude
    reference_areas_m2: tuple[float, ...]  #: per stage, while it is the lowest attached
    mach_table: np.ndarray
    drag_coefficient_table: np.ndarray
    lift_slope_per_rad: float
    drag_scale: float
    density_scale: float

    @property
    def liftoff_mass_kg(self) -> float:
        groups = sum(g.dry_mass_kg + g.propellant_kg for g in self.groups)
        return groups + self.payload_mass_kg + self.fairing_mass_kg

    @property
    def stages(self) -> tuple[PropulsiveGroup, ...]:
        return tuple(g for g in self.groups if g.is_stage)

    @property
    def last_stage(self) -> PropulsiveGroup:
        return self.stages[-1]

    def after_fault(self) -> VehicleModel:
        """The vehicle as it flies after its fault's strike: what an optimum solved from
        the state at the fault flies (the same timeline, the lost thrust gone)."""
        return replace(self, groups=tuple(g.after_fault() for g in self.groups))

    def final_dry_mass_kg(self) -> float:
        """Mass with the last stage's propellant spent: payload plus last-stage dry mass, kg."""
        return self.payload_mass_kg + self.last_stage.dry_mass_kg

    def ideal_delta_v_mps(self) -> float:
        """Tsiolkovsky vacuum Δv of the whole vehicle along its timeline, m/s.

        Mass is followed through the timeline (boosters and stages burning in parallel
        are combined by their mass-weighted exhaust velocity in each interval). The
        fairing is taken to leave at the first stage separation.
        """
        breakpoints = sorted(
            {0.0}
            | {t for g in self.groups for t in (g.ignition_time_s, g.burnout_time_s)}
            | {g.separation_time_s for g in self.groups}
            | {
                g.ignition_time_s + float(t)
                for g in self.groups
                if g.table_time_s is not None
                for t in g.table_time_s
                if t < g.burn_time_s
            }
        )
        mass = self.liftoff_mass_kg
        delta_v = 0.0
        fairing_gone = False
        for start, end in itertools.pairwise(breakpoints):
            burning = [
                g
                for g in self.groups
                if g.ignition_time_s <= start and g.burnout_time_s >= end and g.burn_time_s > 0
            ]
            if burning and end > start:
                flows = [_mean_flow(g, start, end) for g in burning]
                flow = sum(flows)
                if flow == 0.0:  # engines with no mass flow: T / m, constant
                    thrust = sum(
                        g.thrust_vac_n * g.thrust_fraction(0.5 * (start + end) - g.ignition_time_s)
                        for g in burning
                    )
                    delta_v += thrust / mass * (end - start)
                else:
                    exhaust = (
                        sum(
                            f * G0 * g.isp_vac_s
                            for f, g in zip(flows, burning, strict=True)
                            if f > 0.0
                        )
                        / flow
                    )
                    burned = flow * (end - start)
                    delta_v += exhaust * math.log(mass / (mass - burned))
                    mass -= burned
            for g in self.groups:
                if g.separation_time_s == end:
                    mass -= g.dry_mass_kg
                    if g.is_stage and not fairing_gone:
                        mass -= self.fairing_mass_kg
                        fairing_gone = True
        return delta_v


def _mean_flow(group: PropulsiveGroup, start: float, end: float) -> float:
    """Average mass flow of ``group`` over [start, end], kg/s: exact when no table
    breakpoint lies inside the interval (the table is linear between breakpoints)."""
    fractions = [group.thrust_fraction(t - group.ignition_time_s) for t in (start, end)]
    return group.mass_flow_kg_s * 0.5 * sum(fractions)


def burn_time_s(engine: EngineSpec, mass_flow_kg_s: float) -> float:
    """Time to spend the propellant at ``mass_flow_kg_s`` times the thrust-table fraction, s.

    The table is linear between points and held at its last value, so the burned mass is
    a piecewise quadratic in time; the root is found in closed form.
    """
    return _time_at_integral(engine, engine.propellant_kg / mass_flow_kg_s, mass_flow_kg_s)


def _fraction_integral(engine: EngineSpec, tau_s: float) -> float:
    """The thrust-table fraction integrated from ignition to ``tau_s`` s after it, s (the
    burned mass over the nominal flow)."""
    table = engine.thrust_table
    if table is None:
        return tau_s
    times, fractions = table.time_s, table.fraction
    total = 0.0
    for k in range(len(times) - 1):
        t0, t1 = times[k], min(times[k + 1], tau_s)
        if t1 <= t0:
            return total
        f1 = float(np.interp(t1, times, fractions))
        total += 0.5 * (fractions[k] + f1) * (t1 - t0)
    return total + fractions[-1] * max(tau_s - times[-1], 0.0)


def _time_at_integral(engine: EngineSpec, integral_s: float, mass_flow_kg_s: float) -> float:
    """The time after ignition (s) at which the thrust-table fraction integrated from
    ignition reaches ``integral_s`` (1 without a table); ``mass_flow_kg_s`` only words
    the error of a table that ends at zero first."""
    table = engine.thrust_table
    if table is None:
        return integral_s
    times, fractions = table.time_s, table.fraction
    reached = 0.0
    for k in range(len(times) - 1):
        t0, t1 = times[k], times[k + 1]
        f0, f1 = fractions[k], fractions[k + 1]
        segment = 0.5 * (f0 + f1) * (t1 - t0)
        if reached + segment >= integral_s:
            need = integral_s - reached
            slope = (f1 - f0) / (t1 - t0)
            if abs(slope) < 1e-15:
                return t0 + need / f0
            # f0 tau + slope tau^2 / 2 = need
            tau = (-f0 + math.sqrt(f0 * f0 + 2.0 * slope * need)) / slope
            return t0 + tau
        reached += segment
    last = fractions[-1]
    if last <= 0.0:
        raise ValueError(
            f"{engine.name}: the thrust table ends at zero before the propellant is spent "
            f"({(integral_s - reached) * mass_flow_kg_s:.3f} kg left)"
        )
    return times[-1] + (integral_s - reached) / last


def build_vehicle(
    spec: VehicleSpec, dispersion: Dispersion = Dispersion(), fault: Fault | None = None
) -> VehicleModel:
    """Runtime model with the timeline of ignitions, burnouts and separations (of a
    dispersed flight, and one with a fault)."""
    groups = _build_groups(spec, dispersion, fault)
    problems = timeline_problems(spec, groups)
    if problems:
        key, reason = problems[0]
        raise ValueError(f"{spec.name}: {key}: {reason}")

    areas = tuple(s.reference_area_m2 or spec.aero.reference_area_m2 for s in spec.stages)
    return VehicleModel(
        name=spec.name,
        groups=tuple(groups),
        payload_mass_kg=spec.payload_mass_kg,
        fairing_mass_kg=spec.fairing.mass_kg if spec.fairing else 0.0,
        fairing_jettison_altitude_m=(
            spec.fairing.jettison_altitude_km * 1e3
            if spec.fairing and spec.fairing.jettison_altitude_km is not None
            else math.inf
        ),
        fairing_jettison_time_s=(
            spec.fairing.jettison_time_s
            if spec.fairing and spec.fairing.jettison_time_s is not None
            else math.inf
        ),
        reference_areas_m2=areas,
        mach_table=np.asarray(spec.aero.mach, dtype=float),
        drag_coefficient_table=np.asarray(spec.aero.drag_coefficient, dtype=float),
        lift_slope_per_rad=spec.aero.lift_slope_per_rad,
        drag_scale=dispersion.drag,
        density_scale=dispersion.density,
    )



def _build_groups(
    spec: VehicleSpec, dispersion: Dispersion, fault: Fault | None = None
) -> list[PropulsiveGroup]:
    """The core stages, then the booster groups, on the timeline (s after lift-off)."""
    n_stages = len(spec.stages)
    n_groups = n_stages + len(spec.boosters)
    thrust_scales = dispersion.thrust or (1.0,) * n_groups
    isp_scales = dispersion.isp or (1.0,) * n_groups
    if len(thrust_scales) != n_groups or len(isp_scales) != n_groups:
        raise ValueError(f"dispersion scales need {n_groups} values, one per group")
    if fault is not None and not 0 <= fault.group < n_groups:
        raise ValueError(f"fault of group {fault.group}: the vehicle has {n_groups} groups")

    def struck(index: int) -> Fault | None:
        return fault if fault is not None and fault.group == index else None

    boosters = [
        _group(
            booster,
            booster.count,
            False,
            booster.ignition_time_s,
            booster.separation_delay_s,
            thrust_scales[index],
            isp_scales[index],
            dispersion.dry_mass,
            struck(index),
        )
        for index, booster in enumerate(spec.boosters, start=n_stages)
    ]
    stages: list[PropulsiveGroup] = []
    ignition = 0.0
    for number, stage in enumerate(spec.stages):
        ignition += stage.coast_before_s
        # The last stage stays with the payload: it never separates.
        last = number == n_stages - 1
        group = _group(
            stage,
            1,
            True,
            ignition,
            math.inf if last else 0.0,
            thrust_scales[number],
            isp_scales[number],
            dispersion.dry_mass,
            struck(number),
        )
        if number == 0 and fault is not None and boosters and not last:
            # Under a fault the first stage waits for its boosters to go: it takes their
            # separation time itself (t + (t_b - t) need not round to t_b).
            boosters_gone = max(b.separation_time_s for b in boosters)
            if boosters_gone > group.separation_time_s:
                group = replace(group, separation_time_s=boosters_gone)
        stages.append(group)
        ignition = group.separation_time_s
    return stages + boosters


def timeline_problems(
    spec: VehicleSpec, groups: list[PropulsiveGroup] | None = None
) -> list[tuple[str, str]]:
    """``(key, reason)`` for each booster group that ignites or separates after the first
    stage it is strapped to has gone (``groups``: the built ones, default nominal)."""
    groups = _build_groups(spec, Dispersion()) if groups is None else groups
    first_separation = groups[0].separation_time_s
    problems = []
    boosters = [g for g in groups if not g.is_stage]
    for number, g in enumerate(boosters):
        if g.ignition_time_s >= first_separation:
            problems.append((
                f"boosters[{number}].ignition_time_s",
                f"booster group {g.name!r} ignites at {g.ignition_time_s:.3f} s, after the "
                f"first stage it is strapped to has separated ({first_separation:.3f} s)",
            ))
        elif g.separation_time_s > first_separation:
            problems.append((
                f"boosters[{number}].separation_delay_s",
                f"booster group {g.name!r} separates at {g.separation_time_s:.3f} s (burnout "
                f"plus delay), after the first stage it is strapped to ({first_separation:.3f} s)",
            ))
    return problems


def _group(
    engine: EngineSpec,
    count: int,
    is_stage: bool,
    ignition_s: float,
    separation_delay_s: float,
    thrust_scale: float,
    isp_scale: float,
    dry_scale: float,
    fault: Fault | None = None,
) -> PropulsiveGroup:
    if engine.isp_vac_s is None:  # no mass flow: constant mass for a given burn time
        isp, mass_flow, propellant = math.inf, 0.0, 0.0
        assert engine.burn_time_s is not None  # EngineSpec.check
        burn = engine.burn_time_s
    else:
        isp = engine.isp_vac_s
        mass_flow = count * engine.thrust_vac_n * thrust_scale / (G0 * isp)
        propellant = count * engine.propellant_kg
        burn = burn_time_s(engine, mass_flow / count)
    dry = count * engine.dry_mass_kg * dry_scale
    fault_time, fault_scale = math.inf, 1.0
    if fault is not None and fault.kind == "late_separation":
        separation_delay_s += fault.size
    elif fault is not None:
        tau = 0.0 if fault.kind == "no_ignition" else fault.time_s - ignition_s
        if not 0.0 <= tau < burn:
            raise ValueError(
                f"{engine.name}: a {fault.kind} at {fault.time_s:.3f} s is outside its burn "
                f"({ignition_s:.3f} s to {ignition_s + burn:.3f} s)"
            )
        fault_time = ignition_s + tau
        fault_scale = 0.0 if fault.kind == "no_ignition" else 1.0 - fault.size
        if fault_scale <= 0.0:  # the burn ends; the unburnt propellant stays on board
            burned = propellant if mass_flow == 0.0 else (
                mass_flow * _fraction_integral(engine, tau)
            )
            dry, propellant, burn = dry + propellant - burned, burned, tau
        elif mass_flow > 0.0:  # the rest burns at the lower flow
            before = _fraction_integral(engine, tau)
            rest = (engine.propellant_kg * count / mass_flow - before) / fault_scale
            burn = _time_at_integral(engine, before + rest, mass_flow * fault_scale / count)
    table = engine.thrust_table
    return PropulsiveGroup(
        name=engine.name,
        is_stage=is_stage,
        count=count,
        thrust_vac_n=count * engine.thrust_vac_n * thrust_scale * isp_scale,
        mass_flow_kg_s=mass_flow,
        isp_vac_s=isp * isp_scale,
        nozzle_exit_area_m2=count * engine.nozzle_exit_area_m2,
        dry_mass_kg=dry,
        propellant_kg=propellant,
        ignition_time_s=ignition_s,
        burn_time_s=burn,
        separation_time_s=ignition_s + burn + separation_delay_s,
        table_time_s=None if table is None else np.asarray(table.time_s, dtype=float),
        table_fraction=None if table is None else np.asarray(table.fraction, dtype=float),
        fault_time_s=fault_time,
        fault_thrust_scale=fault_scale,
    )
