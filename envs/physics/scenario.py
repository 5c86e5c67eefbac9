"""A mission flown by a vehicle: the runtime models assembled from the data files (SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from . import atmosphere as atm
from . import earth
from .orbit import CircularTarget, ElementsTarget, raan_through_site, target_plane_normal
from .specs import MissionSpec, TargetSpec, VehicleSpec
from .vehicle import Dispersion, Fault, VehicleModel, build_vehicle


@dataclass(frozen=True)
class HorizontalTarget:
    """Burnout over a flat body at ``altitude_m`` with ``horizontal_speed_mps`` along +x and
    no vertical speed; downrange free."""

    altitude_m: float
    horizontal_speed_mps: float


@dataclass(frozen=True)
class Scenario:
    """Everything constant over one mission: body, air, target, start state, rules.

    ``target_normal`` is the unit angular-momentum direction of the target plane; the
    steering frame is built on it. ``initial_state`` is ``(x, y, z, vx, vy, vz, m)``.
    """

    name: str
    vehicle_spec: VehicleSpec
    mission_spec: MissionSpec
    vehicle: VehicleModel
    body: Any
    atmosphere: Any
    wind: atm.WindProfile | None
    target: CircularTarget | ElementsTarget | HorizontalTarget
    target_normal: np.ndarray
    target_semi_major_axis_m: float
    target_eccentricity: float
    target_inclination_rad: float
    initial_state: np.ndarray
    vertical_rise_altitude_m: float  #: 0 when there is no rise, or a timed one
    vertical_rise_time_s: float  #: inf unless the rise is timed
    max_dynamic_pressure_pa: float
    max_heat_flux_w_m2: float
    max_time_s: float
    perigee_tolerance_m: float
    apogee_tolerance_m: float
    inclination_tolerance_rad: float

    @property
    def mu(self) -> float:
        return self.body.mu

    @property
    def target_energy(self) -> float:
        """Specific orbital energy of the target, J/kg."""
        return -self.body.mu / (2.0 * self.target_semi_major_axis_m)

    @property
    def target_perigee_altitude_m(self) -> float:
        return self._target_radius(-1.0) - self.body.reference_radius_m

    @property
    def target_apogee_altitude_m(self) -> float:
        return self._target_radius(+1.0) - self.body.reference_radius_m

    def _target_radius(self, sign: float) -> float:
        return self.target_semi_major_axis_m * (1.0 + sign * self.target_eccentricity)

    def vehicle_with(self, dispersion: Dispersion, fault: Fault | None = None) -> VehicleModel:
        """The vehicle with dispersion scales applied, and ``fault`` (the nominal one is
        ``self.vehicle``)."""
        return build_vehicle(self.vehicle_spec, dispersion, fault)


def build_body(mission: MissionSpec) -> Any:
    """The central body of ``[mission.body]``: the model's defaults, with the file's radius,
    mu, rotation rate and J2 where it gives them."""
    spec = mission.body
    if spec.model == "betts":
        return earth.betts_earth()
    if spec.model == "flat":
        assert spec.gravity_mps2 is not None
        return earth.FlatBody(spec.gravity_mps2)
    given = {
        key: value
        for key, value in (
            ("mu", spec.mu_m3_s2),
            ("radius_m", spec.radius_m),
            ("rotation_rate_rad_s", spec.rotation_rate_rad_s),
            ("j2", spec.j2),
        )
        if value is not None
    }
    if spec.model == "wgs84":
        return earth.WGS84Earth(**given)
    return earth.spherical_earth(**given)


def _start_state(mission: MissionSpec, body: Any) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and velocity (m/s) at t = 0: the given initial state, at rest on the
    launch site, or released over it."""
    if mission.initial_state is not None:
        state = mission.initial_state
        return np.array(state.position_m, dtype=float), np.array(state.velocity_mps, dtype=float)
    site_spec = mission.launch_site
    assert site_spec is not None  # MissionSpec.check
    site = earth.LaunchSite(
        site_spec.name,
        math.radians(site_spec.latitude_deg),
        math.radians(site_spec.longitude_deg),
        site_spec.altitude_m,
    )
    if mission.air_launch is None:
        return site.state_at_rest(body)
    drop = mission.air_launch
    return earth.air_launch_state(
        body,
        site,
        drop.altitude_m,
        drop.ground_speed_mps,
        math.radians(drop.heading_deg),
        math.radians(drop.flight_path_angle_deg),
    )


def build_atmosphere(mission: MissionSpec) -> tuple[Any, atm.WindProfile | None]:
    spec = mission.atmosphere
    if spec.model == "ussa1976":
        model: Any = atm.USSA1976Model()
    elif spec.model == "exponential":
        model = atm.ExponentialAtmosphere(spec.density0_kg_m3, spec.scale_height_m)
    else:
        model = atm.Vacuum()
    wind = None
    if spec.wind is not None:
        wind = atm.WindProfile(
            np.asarray(spec.wind.altitude_km) * 1e3,
            np.asarray(spec.wind.speed_mps),
            np.radians(spec.wind.direction_from_deg),
        )
    return model, wind


def build_scenario(vehicle_spec: VehicleSpec, mission: MissionSpec) -> Scenario:
    """Assemble the runtime scenario; raises ValueError when the mission is impossible."""
    body = build_body(mission)
    atmosphere, wind = build_atmosphere(mission)
    vehicle = build_vehicle(vehicle_spec)
    r0, v0 = _start_state(mission, body)
    spec = mission.target
    inclination = math.radians(spec.inclination_deg or 0.0)
    if spec.kind == "horizontal":
        if math.isfinite(body.reference_radius_m):
            raise ValueError(f"{mission.name}: a horizontal target needs a flat body")
        assert spec.altitude_km is not None and spec.horizontal_speed_mps is not None
        target = HorizontalTarget(spec.altitude_km * 1e3, spec.horizontal_speed_mps)
        semi_major_axis = math.inf
        normal = np.array([0.0, 1.0, 0.0])  # flight in the x-z plane, downrange +x
    elif spec.kind == "circular":
        assert spec.altitude_km is not None
        target: CircularTarget | ElementsTarget = CircularTarget(
            spec.altitude_km * 1e3, inclination
        )
        semi_major_axis = body.reference_radius_m + spec.altitude_km * 1e3
        raan = raan_through_site(np.asarray(r0), inclination, ascending=spec.ascending)
        normal = target_plane_normal(inclination, raan)
    else:
        assert spec.semi_major_axis_km is not None and spec.eccentricity is not None
        assert spec.raan_deg is not None and spec.argp_deg is not None
        semi_major_axis = spec.semi_major_axis_km * 1e3
        raan = math.radians(spec.raan_deg)
        target = ElementsTarget(
            semi_major_axis, spec.eccentricity, inclination, raan, math.radians(spec.argp_deg)
        )
        normal = target_plane_normal(inclination, raan)
    rules = mission.ascent
    tol = mission.tolerances
    return Scenario(
        name=mission.name,
        vehicle_spec=vehicle_spec,
        mission_spec=mission,
        vehicle=vehicle,
        body=body,
        atmosphere=atmosphere,
        wind=wind,
        target=target,
        target_normal=np.asarray(normal, dtype=float),
        target_semi_major_axis_m=semi_major_axis,
        target_eccentricity=spec.eccentricity or 0.0,
        target_inclination_rad=inclination,
        initial_state=np.concatenate([r0, v0, [vehicle.liftoff_mass_kg]]).astype(float),
        vertical_rise_altitude_m=0.0
        if mission.air_launch is not None or rules.vertical_rise_time_s is not None
        else rules.vertical_rise_altitude_m,
        vertical_rise_time_s=math.inf
        if mission.air_launch is not None or rules.vertical_rise_time_s is None
        else rules.vertical_rise_time_s,
        max_dynamic_pressure_pa=rules.max_dynamic_pressure_pa,
        max_heat_flux_w_m2=rules.max_heat_flux_w_m2,
        max_time_s=rules.max_time_s,
        perigee_tolerance_m=tol.perigee_km * 1e3,
        apogee_tolerance_m=tol.apogee_km * 1e3,
        inclination_tolerance_rad=math.radians(tol.inclination_deg),
    )


def rescue_scenario(scenario: Scenario) -> Scenario | None:
    """``scenario`` with its target set to the mission's rescue orbit (circular at the
    rescue altitude, the target's inclination and node sense); ``None`` without one."""
    mission = scenario.mission_spec
    if mission.rescue is None:
        return None
    target = TargetSpec(
        kind="circular",
        altitude_km=mission.rescue.altitude_km,
        inclination_deg=mission.target.inclination_deg,
        ascending=mission.target.ascending,
    )
    rebuilt = build_scenario(scenario.vehicle_spec, replace(mission, target=target, rescue=None))
    return replace(
        rebuilt,
        mission_spec=replace(rebuilt.mission_spec, rescue=mission.rescue),
        vehicle=scenario.vehicle,
        wind=scenario.wind,
        initial_state=scenario.initial_state,
    )
