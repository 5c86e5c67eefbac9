"""3-DOF translational equations of motion of the vehicle, written once for one state or a batch.

State ``y = (x, y, z, vx, vy, vz, m)`` in the body's inertial frame (ECI for a round
Earth, local Cartesian for a flat body): metres, m/s and kg. In IVP form (the form the
Euler-Lagrange costates also use)::

    dr/dt = v
    dv/dt = g(r) + (T(h, t) u + D + L) / m
    dm/dt = -mdot(t)

with ``u`` the unit thrust direction, ``D`` and ``L`` drag and lift on the velocity
relative to the rotating, possibly windy atmosphere, and ``T = T_vac - p(h) A_e`` per
burning group. ``y`` has shape ``(7,)`` (use ``backend.SCALAR``) or ``(N, 7)`` (use
``backend.ARRAY``); the code is the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from .atmosphere import WindProfile
from .backend import ArrayOps, ScalarOps

Ops = ScalarOps | ArrayOps
Number = Any  # a float, or an ndarray of shape (N,)

#: Altitude shape (m, fraction of peak) of a dispersed wind: a mid-latitude profile with
#: its jet-stream maximum near 12 km, fading out by 50 km (after the shape of the MSFC
#: synthetic wind profiles used for launch-vehicle design, NASA TM-X-64757).
WIND_SHAPE = (
    np.array([0.0, 2e3, 5e3, 10e3, 12e3, 15e3, 20e3, 30e3, 50e3]),
    np.array([0.3, 0.5, 0.7, 0.95, 1.0, 0.8, 0.5, 0.3, 0.0]),
)


@dataclass
class FlightParams:
    """What the right-hand side needs of the vehicle at this moment, per flight.

    Per-group lists are in :attr:`VehicleModel.groups` order. Each entry is a float for
    one flight or an array of shape ``(N,)`` for a batch.
    """

    active: list[Number]  #: 1 while the group burns, else 0
    ignition_time_s: list[Number]
    thrust_vac_n: list[Number]
    mass_flow_kg_s: list[Number]
    nozzle_exit_area_m2: list[Number]
    reference_area_m2: Number
    drag_scale: Number
    density_scale: Number
    #: Dispersed wind at the peak of :data:`WIND_SHAPE` (east, north), m/s.
    wind_east_mps: Number = 0.0
    wind_north_mps: Number = 0.0

    def mapped(self, fn: Any) -> FlightParams:
        """``fn`` applied to every per-flight value (to pick rows of a batch, say)."""
        values = {}
        for f in fields(self):
            value = getattr(self, f.name)
            values[f.name] = [fn(v) for v in value] if isinstance(value, list) else fn(value)
        return replace(self, **values)


class AscentDynamics:
    """Right-hand side of the ascent: gravity, thrust with back-pressure, drag and lift.

    Arguments: ``body`` (an :mod:`~ascentgym.envs.physics.earth` body), ``atmosphere``
    (a hot-path model with ``properties(h, ops)``), ``wind`` (a
    :class:`~ascentgym.envs.physics.atmosphere.WindProfile` or ``None``) and the vehicle's
    shared tables: thrust fractions per group (``None`` for constant thrust), Cd(Mach)
    and the lift slope dCL/dalpha (1/rad).
    """

    def __init__(
        self,
        body: Any,
        atmosphere: Any,
        wind: WindProfile | None,
        thrust_tables: list[tuple[np.ndarray, np.ndarray] | None],
        mach_table: np.ndarray,
        drag_coefficient_table: np.ndarray,
        lift_slope_per_rad: float,
        dispersed_wind: bool = False,
    ) -> None:
        self.body = body
        self.atmosphere = atmosphere
        self.wind = wind
        self.thrust_tables = thrust_tables
        self.mach_table = mach_table
        self.drag_coefficient_table = drag_coefficient_table
        self.lift_slope_per_rad = lift_slope_per_rad
        self.omega = body.rotation_rate_rad_s
        self.dispersed_wind = dispersed_wind

    @classmethod
    def for_scenario(cls, scenario: Any, dispersed_wind: bool = False) -> AscentDynamics:
        """The right-hand side of a :class:`~ascentgym.envs.physics.scenario.Scenario`:
        its body, air and vehicle tables (what the env and the baselines both fly)."""
        vehicle = scenario.vehicle
        return cls(
            scenario.body,
            scenario.atmosphere,
            scenario.wind,
            [
                None if g.table_time_s is None else (g.table_time_s, g.table_fraction)
                for g in vehicle.groups
            ],
            vehicle.mach_table,
            vehicle.drag_coefficient_table,
            vehicle.lift_slope_per_rad,
            dispersed_wind,
        )

    # ------------------------------------------------------------------ pieces
    @property
    def windy(self) -> bool:
        """Whether the air moves relative to the body's surface (a profile or a dispersion)."""
        return self.wind is not None or self.dispersed_wind

    def wind_east_north(self, h: Number, p: FlightParams, ops: Ops) -> tuple[Number, Number]:
        """East and north wind (where the air blows toward) at altitude ``h``, m/s: the
        profile plus the dispersed wind of :data:`WIND_SHAPE`."""
        w_east, w_north = 0.0 * h, 0.0 * h
        if self.wind is not None:
            w_east, w_north = self.wind.east_north(h, ops)
        if self.dispersed_wind:
            shape = ops.interp(h, WIND_SHAPE[0], WIND_SHAPE[1])
            w_east = w_east + shape * p.wind_east_mps
            w_north = w_north + shape * p.wind_north_mps
        return w_east, w_north

    def air_velocity(self, x: Number, y: Number, z: Number, h: Number, p: FlightParams, ops: Ops):
        """Velocity of the air in the inertial frame: Earth rotation plus wind, m/s."""
        wx, wy, wz = -self.omega * y, self.omega * x, 0.0 * z
        if self.windy:
            w_east, w_north = self.wind_east_north(h, p, ops)
            (ex, ey, ez), (nx, ny, nz) = self.body.east_north_vectors(x, y, z, ops)
            wx = wx + w_east * ex + w_north * nx
            wy = wy + w_east * ey + w_north * ny
            wz = wz + w_east * ez + w_north * nz
        return wx, wy, wz

    def air_flight_path_angle(
        self,
        x: Number,
        y: Number,
        z: Number,
        vx: Number,
        vy: Number,
        vz: Number,
        p: FlightParams,
        ops: Ops,
    ) -> Number:
        """Flight-path angle of the air-relative velocity above the local horizontal, rad
        (+pi/2 at rest in the air), at position (m) and inertial velocity (m/s)."""
        h = self.body.altitude(x, y, z, ops)
        wx, wy, wz = self.air_velocity(x, y, z, h, p, ops)
        ux, uy, uz = self.body.up(x, y, z, ops)
        rx, ry, rz = vx - wx, vy - wy, vz - wz
        speed = ops.sqrt(rx * rx + ry * ry + rz * rz)
        sine = ops.clip((rx * ux + ry * uy + rz * uz) / ops.maximum(speed, 1e-6), -1.0, 1.0)
        return ops.where(speed < 1e-6, 0.5 * math.pi, ops.asin(sine))

    def thrust_and_flow(self, t: Number, pressure: Number, p: FlightParams, ops: Ops):
        """Total thrust (N) and mass flow (kg/s) of the burning groups at time ``t``."""
        thrust = 0.0
        flow = 0.0
        for g, table in enumerate(self.thrust_tables):
            active = p.active[g]
            if not ops.any(active):  # a group that burns in no flight adds nothing
                continue
            if table is None:
                fraction = 1.0
            else:
                fraction = ops.interp(t - p.ignition_time_s[g], table[0], table[1])
            group_thrust = ops.maximum(
                fraction * p.thrust_vac_n[g] - pressure * p.nozzle_exit_area_m2[g], 0.0
            )
            thrust = thrust + active * group_thrust
            flow = flow + active * fraction * p.mass_flow_kg_s[g]
        return thrust, flow

    def atmosphere_at(self, h: Number, p: FlightParams, ops: Ops):
        """Pressure (Pa), dispersed density (kg/m^3) and speed of sound (m/s) at altitude ``h``."""
        pressure, density, sound = self.atmosphere.properties(h, ops)
        # Shared by thrust, drag, lift and q: computed once in a compiled step.
        return ops.materialized(pressure, density * p.density_scale, sound)

    # ------------------------------------------------------------------ rhs
    def derivatives(
        self, t: Number, state: np.ndarray, direction: tuple, p: FlightParams, ops: Ops
    ) -> np.ndarray:
        """dy/dt for thrust along the unit vector ``direction = (ux, uy, uz)``."""
        x, y, z, vx, vy, vz, m = ops.components(state)
        ux, uy, uz = direction

        h = self.body.altitude(x, y, z, ops)
        pressure, density, sound = self.atmosphere_at(h, p, ops)
        ax, ay, az = self.body.gravity(x, y, z, ops)

        thrust, flow = self.thrust_and_flow(t, pressure, p, ops)
        a_thrust = thrust / m
        ax = ax + a_thrust * ux
        ay = ay + a_thrust * uy
        az = az + a_thrust * uz

        wx, wy, wz = self.air_velocity(x, y, z, h, p, ops)
        rx, ry, rz = vx - wx, vy - wy, vz - wz
        speed = ops.sqrt(rx * rx + ry * ry + rz * rz)
        mach = speed / sound
        cd = ops.interp(mach, self.mach_table, self.drag_coefficient_table) * p.drag_scale
        q_area_over_m = 0.5 * density * speed * p.reference_area_m2 / m  # times speed: q S / m
        drag = q_area_over_m * cd  # (q S Cd / m) / speed, 1/s
        ax = ax - drag * rx
        ay = ay - drag * ry
        az = az - drag * rz

        if self.lift_slope_per_rad:
            # Lift along the part of the body axis (= thrust direction) normal to the
            # relative wind, C_L = C_L,alpha sin(alpha): L/m = (rho S C_L,alpha / 2m)
            # (|w|^2 u - (u.w) w), smooth everywhere (no acos), and C_L,alpha alpha to
            # within alpha^2/6 at small angles.
            lift = 0.5 * density * p.reference_area_m2 / m * self.lift_slope_per_rad
            along = ux * rx + uy * ry + uz * rz
            speed2 = speed * speed
            ax = ax + lift * (speed2 * ux - along * rx)
            ay = ay + lift * (speed2 * uy - along * ry)
            az = az + lift * (speed2 * uz - along * rz)

        return ops.stack((vx, vy, vz, ax, ay, az, -flow))

    def dynamic_pressure(self, state: np.ndarray, p: FlightParams, ops: Ops) -> Number:
        """Dynamic pressure rho v_rel^2 / 2 (Pa) and the free-molecular heat-flux index
        rho v_rel^3 / 2 (W/m^2)."""
        x, y, z, vx, vy, vz = ops.components(state, 6)
        h = self.body.altitude(x, y, z, ops)
        _, density, _ = self.atmosphere_at(h, p, ops)
        wx, wy, wz = self.air_velocity(x, y, z, h, p, ops)
        rx, ry, rz = vx - wx, vy - wy, vz - wz
        speed = ops.sqrt(rx * rx + ry * ry + rz * rz)
        q = 0.5 * density * speed * speed
        return q, q * speed
