"""Fly one vehicle, or a batch, through control intervals with exact staging events.

:class:`Flight` holds the state of one flight (``backend.SCALAR``: floats and a ``(7,)``
state) or of ``N`` flights (``backend.ARRAY``: arrays ``(N,)`` and ``(N, 7)``); the code
is the same. Each call of :meth:`Flight.advance` holds a steering command for a control
interval and integrates with a one-step method, splitting steps so that:

* *time events* (ignition, burnout, separation, thrust-table breakpoints and, with
  ``faults``, each group's thrust loss) fall exactly on a step boundary: the timeline is
  known before flight (see :mod:`.vehicle`);
* *state events* (fairing jettison altitude, end of the vertical rise, engine cutoff at
  the target orbital energy) are located by secant iteration on the integrator itself, to
  1e-9 of the event function's scale (1 um in altitude, 1e-3 J/kg in energy); ground
  impact, which ends the flight, to the linear guess of one step.

Steering: the thrust points at ``pitch`` above the local horizontal (``pi/2`` during the
vertical rise); its horizontal part follows the plane-keeping yaw rule of
:func:`thrust_direction`, plus an optional yaw offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from .atmosphere import ALTITUDE_MIN_M
from .backend import ARRAY, SCALAR, ArrayOps, JaxOps, ScalarOps, components
from .dynamics import AscentDynamics, FlightParams
from .integrators import STEPPERS
from .orbit import CircularTarget
from .scenario import Scenario
from .vehicle import VehicleModel

Ops = ScalarOps | ArrayOps | JaxOps

#: Time-event kinds, in the order they are applied when simultaneous.
IGNITION, BURNOUT, SEPARATION, BREAKPOINT = "ignition", "burnout", "separation", "breakpoint"
JETTISON = "jettison"  #: a fairing that goes at a set time
RISE_TIMER = "rise_timer"  #: a vertical rise that lasts a set time
FAULT = "fault"  #: a group's thrust loss (``PropulsiveGroup.fault_time_s``)
#: State events: the event function crosses zero from below.
FAIRING, RISE_END, CUTOFF, GROUND = "fairing", "rise_end", "cutoff", "ground"
_TIME_TOLERANCE_S = 1e-9
_SECANT_ITERATIONS = 3
#: An event function (scaled: km, MJ/kg) this close to zero counts as located.
_EVENT_TOLERANCE = 1e-9
#: Batches with at most this many flights at an event locate them one by one with floats.
_ROW_BY_ROW = 16
#: A compiled batch locates events on this fraction of its rows (gathered), or on all.
_FUSED_LOCATE_FRACTION = 1 / 8
#: Upper bound of an ascent's sink rate, m/s (above orbital speed), for :meth:`Flight._dive_limit`.
_MAX_SINK_MPS = 10_000.0


@dataclass(frozen=True)
class TimeEvent:
    kind: str
    group: int


@dataclass(frozen=True)
class Steering:
    """A steering command held over one control interval (floats, or arrays for a batch)."""

    pitch_rad: Any
    yaw_offset_rad: Any = 0.0


class Flight:
    """One flight or a batch of flights of ``scenario`` (see the module docstring)."""

    def __init__(
        self,
        scenario: Scenario,
        ops: Ops = SCALAR,
        integrator: str = "rk4",
        max_substep_s: float = 1.0,
        max_yaw_rad: float = math.radians(30.0),
        dispersed_wind: bool = False,
        faults: bool = False,
    ) -> None:
        if integrator not in STEPPERS:
            raise ValueError(
                f"integrator {integrator!r} is not a one-step method; "
                f"choose from {sorted(STEPPERS)}"
            )
        self.scenario = scenario
        self.ops = ops
        self.step_method = STEPPERS[integrator]
        self.max_substep_s = max_substep_s
        self.max_yaw_rad = max_yaw_rad
        self.tan_max_yaw = math.tan(max_yaw_rad)
        vehicle = scenario.vehicle
        self.dynamics = AscentDynamics.for_scenario(scenario, dispersed_wind)
        self.time_events = self._time_event_kinds(vehicle, faults)
        self.fairing_altitude_m = vehicle.fairing_jettison_altitude_m
        site_altitude = float(scenario.body.altitude(*scenario.initial_state[:3].tolist(), SCALAR))
        self.rise_end_altitude_m = (
            site_altitude + scenario.vertical_rise_altitude_m
            if scenario.vertical_rise_altitude_m > 0
            else math.inf
        )
        n = scenario.target_normal
        self.normal = (float(n[0]), float(n[1]), float(n[2]))
        self.azimuth_steering = isinstance(scenario.target, CircularTarget) and math.isfinite(
            scenario.body.reference_radius_m
        )
        self.cos_inclination = math.cos(scenario.target_inclination_rad)
        self.node_sign = 1.0 if scenario.mission_spec.target.ascending else -1.0
        self.target_energy = scenario.target_energy
        self.target_a = scenario.target_semi_major_axis_m

    # ------------------------------------------------------------------ set-up
    @staticmethod
    def _time_event_kinds(vehicle: VehicleModel, faults: bool = False) -> list[TimeEvent]:
        """The time events of every flight: the nominal timeline's, and with ``faults`` a
        thrust loss per group (at inf in a flight without one)."""
        events = []
        for g, group in enumerate(vehicle.groups):
            events += [TimeEvent(IGNITION, g), TimeEvent(BURNOUT, g), TimeEvent(SEPARATION, g)]
            if group.table_time_s is not None:
                events += [TimeEvent(BREAKPOINT, g)] * (len(group.table_time_s) - 2)
        if math.isfinite(vehicle.fairing_jettison_time_s):
            events.append(TimeEvent(JETTISON, -1))
        events.append(TimeEvent(RISE_TIMER, -1))
        if faults:
            events += [TimeEvent(FAULT, g) for g in range(len(vehicle.groups))]
        return events

    def _event_times(self, vehicle: VehicleModel) -> list[float]:
        times, breakpoint_k = [], {}
        for event in self.time_events:
            group = vehicle.groups[event.group]
            if event.kind == IGNITION:
                times.append(group.ignition_time_s)
            elif event.kind == BURNOUT:
                times.append(group.burnout_time_s)
            elif event.kind == SEPARATION:
                times.append(group.separation_time_s)
            elif event.kind == JETTISON:
                times.append(vehicle.fairing_jettison_time_s)
            elif event.kind == RISE_TIMER:
                times.append(self.scenario.vertical_rise_time_s)
            elif event.kind == FAULT:
                times.append(group.fault_time_s)
            else:
                k = breakpoint_k.get(event.group, 1)
                breakpoint_k[event.group] = k + 1
                times.append(group.ignition_time_s + float(group.table_time_s[k]))
        return times

    def start(
        self, vehicles: list[VehicleModel], winds: list[tuple[float, float]] | None = None
    ) -> None:
        """Put every flight on its launch state; ``vehicles`` holds one (dispersed) model per
        flight (exactly one for a scalar flight), ``winds`` the dispersed (east, north)
        peak winds in m/s (see :data:`.dynamics.WIND_SHAPE`)."""
        if not self.ops.is_array and len(vehicles) != 1:
            raise ValueError("a scalar Flight flies exactly one vehicle")
        per_flight = self._per_flight
        groups = range(len(self.scenario.vehicle.groups))
        self.n = len(vehicles)
        self.params = FlightParams(
            active=[per_flight([0.0] * self.n) for _ in groups],
            ignition_time_s=[
                per_flight([v.groups[g].ignition_time_s for v in vehicles]) for g in groups
            ],
            thrust_vac_n=[per_flight([v.groups[g].thrust_vac_n for v in vehicles]) for g in groups],
            mass_flow_kg_s=[
                per_flight([v.groups[g].mass_flow_kg_s for v in vehicles]) for g in groups
            ],
            nozzle_exit_area_m2=[
                per_flight([v.groups[g].nozzle_exit_area_m2 for v in vehicles]) for g in groups
            ],
            reference_area_m2=per_flight([v.reference_areas_m2[0] for v in vehicles]),
            drag_scale=per_flight([v.drag_scale for v in vehicles]),
            density_scale=per_flight([v.density_scale for v in vehicles]),
            wind_east_mps=per_flight([w[0] for w in winds] if winds else [0.0] * len(vehicles)),
            wind_north_mps=per_flight([w[1] for w in winds] if winds else [0.0] * len(vehicles)),
        )
        times = [self._event_times(v) for v in vehicles]
        self.event_time = [per_flight([t[e] for t in times]) for e in range(len(self.time_events))]
        self.dry_mass = [per_flight([v.groups[g].dry_mass_kg for v in vehicles]) for g in groups]
        #: Thrust and flow scale of each group after its thrust loss (1: none), per flight.
        self.fault_scale = [
            per_flight([v.groups[g].fault_thrust_scale for v in vehicles]) for g in groups
        ]
        n_stages = len(self.scenario.vehicle.stages)
        #: Reference area per stage (while it is the lowest attached), per flight, m^2.
        self.stage_areas = [
            per_flight([v.reference_areas_m2[k] for v in vehicles]) for k in range(n_stages)
        ]
        self.fairing_mass = per_flight([v.fairing_mass_kg for v in vehicles])
        mass = [v.liftoff_mass_kg for v in vehicles]
        state = np.tile(self.scenario.initial_state, (self.n, 1))
        state[:, 6] = mass
        # A batch is kept column-major: each state component is contiguous (see backend.stack).
        self.y = np.asfortranarray(state) if self.ops.is_array else state[0].copy()
        self.t = per_flight([0.0] * self.n)
        self.event_done = [per_flight([False] * self.n) for _ in self.time_events]
        self.stage_index = per_flight([0] * self.n)
        self.fairing_on = per_flight([v.fairing_mass_kg > 0 for v in vehicles])
        timed = math.isfinite(self.scenario.vertical_rise_time_s)
        self.rising = per_flight([self.scenario.vertical_rise_altitude_m > 0 or timed] * self.n)
        self.engine_on = per_flight([True] * self.n)
        self.cut_off = per_flight([False] * self.n)
        #: Specific orbital energy at which each flight's engine is cut, J/kg: the
        #: target's, or a lower orbit's once guidance has aimed there (:meth:`aim`).
        self.cutoff_energy = per_flight([self.target_energy] * self.n)
        self.crashed = per_flight([False] * self.n)
        self.next_event_time = per_flight([0.0] * self.n)  # the ignitions at t = 0
        self._event_values: tuple[Any, dict[str, Any]] = (None, {})
        self._apply_time_events()
        q, heat = self.dynamics.dynamic_pressure(self.y, self.params, self.ops)
        self.dynamic_pressure, self.max_dynamic_pressure, self.max_heat_flux = q, q, heat

    def restart(
        self,
        rows: np.ndarray,
        vehicles: list[VehicleModel],
        winds: list[tuple[float, float]] | None = None,
    ) -> None:
        """Batch only: put the flights ``rows`` (indices) back on the launch state."""
        fresh = Flight.__new__(Flight)
        fresh.__dict__.update(self.__dict__)
        fresh.start(vehicles, winds)
        self.copy_rows(rows, fresh, np.arange(len(rows)))

    def copy_rows(self, rows: np.ndarray, source: Flight, source_rows: np.ndarray) -> None:
        """Batch only: put the flights ``rows`` (indices) on the states of ``source``'s
        flights ``source_rows`` (a batch of the same scenario): state, time, events and
        vehicle parameters, so they fly on exactly as those flights would."""
        _copy_rows(self, source, _PER_FLIGHT, rows, source_rows)
        _copy_rows(self.params, source.params, _PARAMS, rows, source_rows)
        self._event_values = (None, {})

    def aim(self, energy_j_kg: float, rows: Any = None) -> None:
        """Cut the engine off at the specific orbital energy ``energy_j_kg`` (J/kg) from
        now on, in place of the target's: a guidance law's abort to a lower orbit (the
        flights ``rows`` of a batch, a mask or indices; default all). A flight already at
        or above that energy is cut off now."""
        ops = self.ops
        if ops.is_array:
            aimed = np.zeros(self.n, dtype=bool)
            aimed[slice(None) if rows is None else rows] = True
            self.cutoff_energy = np.where(aimed, energy_j_kg, self.cutoff_energy)
        else:
            aimed = True
            self.cutoff_energy = energy_j_kg
        self._event_values = (None, {})
        above = self.state_event_values(self.y, ops)[CUTOFF] >= 0.0
        due = ops.logical_and(ops.logical_and(aimed, self._pending(ops)[CUTOFF]), above)
        if np.any(due):
            self._apply_state_event(CUTOFF, due)

    def carry(self) -> dict[str, Any]:
        """Everything that changes in flight, per flight (a pytree for a compiled step)."""
        return {
            **{name: getattr(self, name) for name in _PER_FLIGHT},
            "params": {name: getattr(self.params, name) for name in _PARAMS},
        }

    def load(self, carry: dict[str, Any]) -> None:
        """Take on the values of a :meth:`carry` (in place of the current ones)."""
        for name in _PER_FLIGHT:
            setattr(self, name, carry[name])
        self.params = replace(self.params, **carry["params"])
        self._event_values = (None, {})

    def _per_flight(self, values: list) -> Any:
        if self.ops.is_array:
            return np.array(values)
        return values[0]

    # ------------------------------------------------------------------ steering
    def thrust_direction(self, state: np.ndarray, attitude: tuple, ops: Ops):
        """Unit thrust vector from the held attitude (see :meth:`attitude`) and the yaw rule.

        The yaw rule steers the horizontal thrust along the horizontal velocity still to be
        gained, ``(V_t - v_d) d - v_n n``: ``d`` is the wanted horizontal direction of flight,
        ``n = up x d``, ``V_t`` the target orbit's vis-viva speed at the current radius; the
        deficit ``V_t - v_d`` is floored at 5 % of ``V_t`` and the yaw limited to
        +-``max_yaw_rad`` before the optional offset is added.

        * Circular target (node free): ``d`` points along the azimuth ``beta`` of the target
          inclination at the current latitude, ``sin(beta) = cos(i) / cos(lat)``
          (northbound for an ascending insertion), so the inclination is met wherever the
          insertion happens.
        * Five-element target, or a flat body: ``d`` lies in the fixed target plane.
        """
        cos_pitch, sin_pitch, offset = attitude
        x, y, z, vx, vy, vz = components(state, 6)
        upx, upy, upz = self.scenario.body.up(x, y, z, ops)
        if self.azimuth_steering:
            cos_lat = ops.sqrt(upx * upx + upy * upy)
            ex, ey = -upy / cos_lat, upx / cos_lat  # east (ez = 0)
            nox, noy, noz = -upz * ey, upz * ex, upx * ey - upy * ex  # north = up x east
            sin_beta = ops.clip(self.cos_inclination / cos_lat, -1.0, 1.0)
            cos_beta = self.node_sign * ops.sqrt(1.0 - sin_beta * sin_beta)
            dx = sin_beta * ex + cos_beta * nox
            dy = sin_beta * ey + cos_beta * noy
            dz = cos_beta * noz
            nx, ny, nz = upy * dz - upz * dy, upz * dx - upx * dz, upx * dy - upy * dx
        else:
            nx, ny, nz = self.normal
            dx, dy, dz = ny * upz - nz * upy, nz * upx - nx * upz, nx * upy - ny * upx
            d_norm = ops.sqrt(dx * dx + dy * dy + dz * dz)
            dx, dy, dz = dx / d_norm, dy / d_norm, dz / d_norm
        v_d = vx * dx + vy * dy + vz * dz
        v_n = vx * nx + vy * ny + vz * nz
        goal = self.goal_speed(x, y, z, ops)
        deficit = ops.maximum(goal - v_d, 0.05 * goal)
        # yaw = clip(atan2(-v_n, deficit), +-max): deficit > 0, so through its tangent.
        tan_yaw = ops.clip(-v_n / deficit, -self.tan_max_yaw, self.tan_max_yaw)
        cos_yaw = 1.0 / ops.sqrt(1.0 + tan_yaw * tan_yaw)
        sin_yaw = tan_yaw * cos_yaw
        if offset is not None:
            cos_offset, sin_offset = offset
            cos_yaw, sin_yaw = (
                cos_yaw * cos_offset - sin_yaw * sin_offset,
                sin_yaw * cos_offset + cos_yaw * sin_offset,
            )
        hx, hy, hz = (
            cos_yaw * dx + sin_yaw * nx,
            cos_yaw * dy + sin_yaw * ny,
            cos_yaw * dz + sin_yaw * nz,
        )
        return (
            cos_pitch * hx + sin_pitch * upx,
            cos_pitch * hy + sin_pitch * upy,
            cos_pitch * hz + sin_pitch * upz,
        )

    def air_flight_path_angle(self) -> Any:
        """Flight-path angle of the air-relative velocity above the local horizontal, rad,
        of every flight (+pi/2 at rest in the air)."""
        return self.dynamics.air_flight_path_angle(*components(self.y, 6), self.params, self.ops)

    @staticmethod
    def attitude(steering: Steering, rising: Any, ops: Ops) -> tuple:
        """What the thrust direction needs of a held steering command: cos and sin of the
        pitch (vertical while ``rising``), and of the yaw offset (``None`` when zero)."""
        pitch = ops.where(rising, 0.5 * math.pi, steering.pitch_rad)
        cos_pitch = ops.where(rising, 0.0, ops.cos(pitch))
        offset = steering.yaw_offset_rad
        if not ops.any(offset != 0.0):
            return cos_pitch, ops.where(rising, 1.0, ops.sin(pitch)), None
        return cos_pitch, ops.where(rising, 1.0, ops.sin(pitch)), (ops.cos(offset), ops.sin(offset))

    def goal_speed(self, x: Any, y: Any, z: Any, ops: Ops) -> Any:
        """Speed of the target orbit at the current radius (vis-viva), m/s."""
        r = ops.sqrt(x * x + y * y + z * z)
        return ops.sqrt(ops.maximum(self.scenario.mu * (2.0 / r - 1.0 / self.target_a), 0.0))

    def rhs(self, params: FlightParams, steering: Steering, rising: Any, ops: Ops):
        """``f(t, y)`` for the integrator, with the steering held."""
        dynamics = self.dynamics

        attitude = self.attitude(steering, rising, ops)

        def f(t: Any, state: np.ndarray) -> np.ndarray:
            direction = self.thrust_direction(state, attitude, ops)
            return dynamics.derivatives(t, state, direction, params, ops)

        return f

    # ------------------------------------------------------------------ events
    def state_event_values(
        self, state: np.ndarray, ops: Ops, cutoff_energy: Any = None
    ) -> dict[str, Any]:
        """Event functions (each crosses zero from below when its event happens);
        ``cutoff_energy`` (J/kg) of the rows of ``state``, default every flight's."""
        if cutoff_energy is None:
            cutoff_energy = self.cutoff_energy
        x, y, z, vx, vy, vz = components(state, 6)
        h = self.scenario.body.altitude(x, y, z, ops)
        r = ops.sqrt(x * x + y * y + z * z)
        energy = 0.5 * (vx * vx + vy * vy + vz * vz) - self.scenario.mu / r
        return {
            FAIRING: (h - self.fairing_altitude_m) * 1e-3,
            RISE_END: (h - self.rise_end_altitude_m) * 1e-3,
            CUTOFF: (energy - cutoff_energy) * 1e-6,
            GROUND: -h * 1e-3,
        }

    def _pending(self, ops: Ops) -> dict[str, Any]:
        flying = ops.logical_not(ops.logical_or(self.cut_off, self.crashed))
        return {
            FAIRING: ops.logical_and(self.fairing_on, flying),
            RISE_END: ops.logical_and(self.rising, flying),
            CUTOFF: flying,
            GROUND: flying,
        }

    def _next_event_time(self) -> Any:
        """Time of each flight's next pending time event, s (inf when none is left)."""
        ops = self.ops
        next_time = self.t * 0.0 + math.inf
        for e in range(len(self.time_events)):
            next_time = ops.minimum(
                next_time, ops.where(self.event_done[e], math.inf, self.event_time[e])
            )
        return next_time

    def _apply_time_events(self) -> None:
        ops = self.ops
        if not ops.any(self.next_event_time - self.t <= _TIME_TOLERANCE_S):
            return
        for e, event in enumerate(self.time_events):
            due = ops.logical_and(
                ops.logical_not(self.event_done[e]),
                self.event_time[e] - self.t <= _TIME_TOLERANCE_S,
            )
            if not ops.any(due):
                continue
            self.event_done[e] = ops.logical_or(self.event_done[e], due)
            g = event.group
            if event.kind == IGNITION:
                self.params.active[g] = ops.where(
                    ops.logical_and(due, self.engine_on), 1.0, self.params.active[g]
                )
            elif event.kind == BURNOUT:
                self.params.active[g] = ops.where(due, 0.0, self.params.active[g])
            elif event.kind == SEPARATION:
                mass = self.y[..., 6]
                self.y = ops.set_column(self.y, 6, ops.where(due, mass - self.dry_mass[g], mass))
                if self.scenario.vehicle.groups[g].is_stage:
                    self._drop_stage(due)
            elif event.kind == JETTISON:
                self._apply_state_event(FAIRING, ops.logical_and(due, self.fairing_on))
            elif event.kind == RISE_TIMER:
                self._apply_state_event(RISE_END, due)
            elif event.kind == FAULT:
                scale = ops.where(due, self.fault_scale[g], 1.0)
                self.params.thrust_vac_n[g] = self.params.thrust_vac_n[g] * scale
                self.params.mass_flow_kg_s[g] = self.params.mass_flow_kg_s[g] * scale
        self.next_event_time = self._next_event_time()

    def _drop_stage(self, due: Any) -> None:
        ops = self.ops
        n_stages = len(self.scenario.vehicle.stages)
        self.stage_index = ops.where(
            due, ops.minimum(self.stage_index + 1, n_stages - 1), self.stage_index
        )
        area = self.stage_areas[0]
        for k in range(1, n_stages):
            area = ops.where(self.stage_index == k, self.stage_areas[k], area)
        self.params.reference_area_m2 = area

    def _apply_state_event(self, kind: str, due: Any) -> None:
        ops = self.ops
        if kind == FAIRING:
            mass = self.y[..., 6]
            self.y = ops.set_column(self.y, 6, ops.where(due, mass - self.fairing_mass, mass))
            self.fairing_on = ops.logical_and(self.fairing_on, ops.logical_not(due))
        elif kind == RISE_END:
            self.rising = ops.logical_and(self.rising, ops.logical_not(due))
        elif kind == CUTOFF:
            self.cut_off = ops.logical_or(self.cut_off, due)
            self.engine_on = ops.logical_and(self.engine_on, ops.logical_not(due))
            for g in range(len(self.params.active)):
                self.params.active[g] = ops.where(due, 0.0, self.params.active[g])
        else:
            self.crashed = ops.logical_or(self.crashed, due)

    # ------------------------------------------------------------------ stepping
    def advance(self, duration_s: float, steering: Steering, rows: Any = None) -> None:
        """Fly ``duration_s`` seconds with ``steering`` held, stopping early at cutoff or
        impact. ``rows`` (batch only): a boolean mask of the flights to advance."""
        ops = self.ops
        flying = ops.logical_not(ops.logical_or(self.cut_off, self.crashed))
        if rows is not None:
            flying = ops.logical_and(flying, rows)
        remaining = ops.where(flying, duration_s, 0.0)
        self.max_dynamic_pressure = self.max_dynamic_pressure * 0.0
        self.max_heat_flux = self.max_heat_flux * 0.0
        ops.repeat_while(
            lambda left: left > _TIME_TOLERANCE_S,
            lambda left: self._advance_substep(left, steering),
            remaining,
            self,
        )

    def _advance_substep(self, remaining: Any, steering: Steering) -> Any:
        """One sub-step of :meth:`advance` (the time events at its end included) of the
        flights with time ``remaining`` (s); returns the time left after it."""
        ops = self.ops
        h = ops.minimum(remaining, self.max_substep_s)
        h = ops.minimum(h, ops.maximum(self.next_event_time - self.t, 0.0))
        h = ops.minimum(h, self._dive_limit())
        h = ops.where(remaining > _TIME_TOLERANCE_S, h, 0.0)
        h = self._substep(h, steering)
        remaining = remaining - h
        stopped = ops.logical_or(self.cut_off, self.crashed)
        remaining = ops.where(stopped, 0.0, remaining)
        self._apply_time_events()
        q, heat = self.dynamics.dynamic_pressure(self.y, self.params, ops)
        self.dynamic_pressure = q
        self.max_dynamic_pressure = ops.maximum(self.max_dynamic_pressure, q)
        self.max_heat_flux = ops.maximum(self.max_heat_flux, heat)
        return remaining

    def _dive_limit(self) -> Any:
        """Longest sub-step (s) a descending flight may take: it sinks at most to half the
        atmosphere model's floor (ALTITUDE_MIN_M) before the impact is located, so no
        integrator stage is evaluated outside the model (inf when climbing or high up).

        The altitude comes from the event values :meth:`_substep` needs anyway (kept for
        it); the sink rate is computed only when a flight is low enough to reach the floor
        within a sub-step at any speed below :data:`_MAX_SINK_MPS`."""
        ops = self.ops
        cached_state, values = self._event_values
        if cached_state is not self.y:
            values = self.state_event_values(self.y, ops)
            self._event_values = (self.y, values)
        depth = -1e3 * values[GROUND] - 0.5 * ALTITUDE_MIN_M
        if not ops.any(depth < _MAX_SINK_MPS * self.max_substep_s):
            return math.inf
        x, y, z, vx, vy, vz = components(self.y, 6)
        sinking = -(x * vx + y * vy + z * vz) / ops.sqrt(x * x + y * y + z * z)
        return ops.where(
            sinking > 1.0, ops.maximum(depth, 1.0) / ops.maximum(sinking, 1.0), math.inf
        )

    def _substep(self, h: Any, steering: Steering) -> Any:
        """One integrator step of ``h`` (per flight), cut short at the first state event.
        Returns the step actually taken."""
        ops = self.ops
        t0, y0 = self.t, self.y
        f = self.rhs(self.params, steering, self.rising, ops)
        y1 = self.step_method(f, t0, y0, h)
        # The event functions do not depend on mass, so the values at the end of the last
        # sub-step still hold after a separation changed the mass in place.
        cached_state, before = self._event_values
        if cached_state is not y0:
            before = self.state_event_values(y0, ops)
        after = self.state_event_values(y1, ops)
        self._event_values = (y1, after)
        pending = self._pending(ops)
        first_fraction = 1.0 + 0.0 * h
        first_kind: dict[str, Any] = {}
        for kind in (FAIRING, RISE_END, CUTOFF, GROUND):
            crossed = ops.logical_and(
                pending[kind], ops.logical_and(before[kind] < 0.0, after[kind] >= 0.0)
            )
            if not ops.any(crossed):
                continue
            fraction = ops.where(
                crossed, before[kind] / ops.where(crossed, before[kind] - after[kind], 1.0), 2.0
            )
            first_kind[kind] = (crossed, fraction)
            first_fraction = ops.minimum(first_fraction, fraction)
        # An impact that starts at or below the ground (no crossing to locate).
        sunk = ops.logical_and(pending[GROUND], after[GROUND] > 1e-3)
        if not first_kind:
            self.t, self.y = t0 + h, y1
            if ops.any(sunk):
                self._apply_state_event(GROUND, sunk)
            return h
        located = False
        for crossed, _ in first_kind.values():
            located = ops.logical_or(located, crossed)
        kind_of = {
            kind: ops.logical_and(c, fr <= first_fraction) for kind, (c, fr) in first_kind.items()
        }
        h_event, y_event = self._locate(t0, y0, h, y1, first_fraction, located, kind_of, steering)
        self.t = t0 + h_event
        self.y = y_event
        for kind, due in kind_of.items():
            self._apply_state_event(kind, due)
        sunk = ops.logical_and(sunk, ops.logical_not(located))
        if ops.any(sunk):
            self._apply_state_event(GROUND, sunk)
        return h_event

    def _locate(self, t0, y0, h, y1, fraction, located, kind_of, steering):
        """The step to the first state event of each flight in ``located``, and the state
        there. In a numpy batch, a few such flights are located one by one with float ops
        (numpy's per-call cost would dominate on a handful of rows), many together on the
        subset; a compiled batch gathers them an eighth of its rows at a time."""
        ops = self.ops
        if not ops.is_array:
            return self._secant(
                t0, y0, h, fraction, kind_of, self.params, steering, self.rising, SCALAR,
                self.cutoff_energy,
            )
        pitch = steering.pitch_rad + 0.0 * h
        yaw = steering.yaw_offset_rad + 0.0 * h

        def on_rows(take: Any, ops: Ops) -> tuple:
            """The secant iteration on the rows ``take`` picks from per-flight arrays."""
            return self._secant(
                take(t0),
                take(y0),
                take(h),
                take(fraction),
                {kind: take(mask) for kind, mask in kind_of.items()},
                self.params.mapped(take),
                Steering(take(pitch), take(yaw)),
                take(self.rising),
                ops,
                take(self.cutoff_energy),
            )

        if ops.traced:
            few = min(self.n, max(_ROW_BY_ROW, int(self.n * _FUSED_LOCATE_FRACTION)))
            return ops.on_rows(located, lambda take: on_rows(take, ops), (h, y1), few)
        rows = np.flatnonzero(located)
        h_event = np.array(h, dtype=float, copy=True)
        y_event = y1.copy()
        if rows.size <= _ROW_BY_ROW:
            for i in rows:
                h_event[i], y_event[i] = on_rows(lambda a, i=i: _row(a, i), SCALAR)
        else:
            h_event[rows], y_event[rows] = on_rows(lambda a: np.asarray(a)[rows], ARRAY)
        return h_event, y_event

    def _secant(self, t0, y0, h, fraction, kinds, params, steering, rising, ops, cutoff_energy):
        """Secant iteration on the step fraction ``s`` of ``h`` until the event function of
        ``kinds`` (masks per event kind) is zero; starts from the linear guess ``fraction``
        (``cutoff_energy``: the rows' own, J/kg). Returns the step ``s h`` and the state
        there."""
        f = self.rhs(params, steering, rising, ops)

        def event_value(y):
            values = self.state_event_values(y, ops, cutoff_energy)
            total = 0.0
            for kind, mask in kinds.items():
                total = total + ops.where(mask, values[kind], 0.0)
            return total

        s_high = fraction
        y_try = self.step_method(f, t0, y0, s_high * h)
        # Ground impact ends the flight: the linear guess (metres) is kept as its point.
        # Each flight iterates until its own event is located, whatever the others do.
        refine = False
        for kind, mask in kinds.items():
            if kind != GROUND:
                refine = ops.logical_or(refine, mask)

        def unlocated(v: tuple) -> Any:
            _, _, _, g_high, _, count = v
            return ops.logical_and(
                ops.logical_and(refine, ops.fabs(g_high) > _EVENT_TOLERANCE),
                count < _SECANT_ITERATIONS,
            )

        def iterate(v: tuple) -> tuple:
            s_low, g_low, s_high, g_high, y_try, count = v
            active = unlocated(v)
            denom = g_high - g_low
            s_new = ops.where(
                ops.fabs(denom) > 0.0,
                s_high - g_high * (s_high - s_low) / ops.where(denom == 0.0, 1.0, denom),
                s_high,
            )
            s_low, g_low = ops.where(active, s_high, s_low), ops.where(active, g_high, g_low)
            s_high = ops.where(active, ops.clip(s_new, 0.0, 1.0), s_high)
            y_try = self.step_method(f, t0, y0, s_high * h)
            return s_low, g_low, s_high, event_value(y_try), y_try, count + 1

        start = (0.0 * h, event_value(y0), s_high, event_value(y_try), y_try, 0)
        _, _, s_high, _, y_try, _ = ops.repeat_while(unlocated, iterate, start, None)
        return s_high * h, y_try


#: Per-flight attributes of :class:`Flight` (arrays in a batch), for :meth:`Flight.copy_rows`.
_PER_FLIGHT = (
    "event_time",
    "dry_mass",
    "fault_scale",
    "fairing_mass",
    "stage_areas",
    "y",
    "t",
    "event_done",
    "next_event_time",
    "stage_index",
    "fairing_on",
    "rising",
    "engine_on",
    "cut_off",
    "cutoff_energy",
    "crashed",
    "dynamic_pressure",
    "max_dynamic_pressure",
    "max_heat_flux",
)
_PARAMS = tuple(f.name for f in fields(FlightParams))


def _copy_rows(
    target: Any, source: Any, names: tuple[str, ...], rows: np.ndarray, source_rows: np.ndarray
) -> None:
    """``target.name[rows] = source.name[source_rows]`` for each attribute in ``names``
    (per-flight arrays, or lists of them), on copies (the arrays may be shared)."""
    for name in names:
        mine, theirs = getattr(target, name), getattr(source, name)
        if isinstance(mine, list):
            for k, value in enumerate(theirs):
                mine[k] = _scattered(mine[k], rows, np.asarray(value)[source_rows])
        else:
            setattr(target, name, _scattered(mine, rows, np.asarray(theirs)[source_rows]))


def _row(values: Any, i: int) -> Any:
    """Row ``i`` of a per-flight array: a float or bool, or a copy of a state row."""
    value = np.asarray(values)[i]
    return value.copy() if value.ndim else value.item()


def _scattered(target: np.ndarray, rows: np.ndarray, values: np.ndarray) -> np.ndarray:
    out = np.array(target, copy=True)
    out[rows] = values
    return out
