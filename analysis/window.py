"""The altitude-inclination window that meets imaging requirements, each bound, the optimum.

Constraints (modules in brackets):

* GSD from the pixel, h p / f ≤ GSD, and from diffraction, 1.22 λ h / D ≤ GSD: upper
  altitudes [:mod:`.imaging`];
* swath on the curved Earth ≥ the swath wanted: a lower altitude (with a field of view);
* orbital lifetime in USSA1976 ≥ the lifetime wanted: a lower altitude [:mod:`.lifetime`];
  USSA1976 ends at 1000 km, so does the search;
* latitude: the track plus the sensor's reach covers the band, i ≥ φ_max − λ(h); launch
  site: a direct ascent needs i ≥ |φ_site| (both mirrored for retrograde orbits) [:mod:`.coverage`];
* mean revisit in acceptable light ≤ the revisit wanted: it falls with altitude (wider
  access) and rises with inclination (tracks run more east-west at low latitudes), with the
  fraction of lit crossings of :mod:`.illumination` (sun-synchronous orbits: the best node
  local time for the band; any other orbit drifts through all local times);
* repeat ground tracks in the window are listed [:mod:`.coverage`, :mod:`.secular`].

The **optimum** is the lowest orbit meeting every requirement (most payload, finest GSD),
then the lowest inclination there (nearest the launch site's latitude, least launch Δv).
Every requirement gets better or no worse at a lower inclination, so for orbits whose node
drifts the optimum is i*(h) = max(φ_max − λ(h), |φ_site|) at the lowest altitude where
every lower altitude bound holds; sun-synchronous orbits are searched beside them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from ascentgym.envs.physics.constants import WGS84_A_M
from scipy.optimize import brentq

from . import coverage, illumination, imaging, lifetime, secular
from .requirements import RequirementsSpec

#: An orbit within this of the sun-synchronous inclination is treated as sun-synchronous.
SUN_SYNCHRONOUS_TOLERANCE_RAD = math.radians(0.05)
#: Local times of the ascending node tried for a sun-synchronous orbit, h.
NODE_LOCAL_TIMES_H = np.arange(0.0, 24.0, 0.25)
#: Spacing of the band latitudes at which revisit and light are evaluated, rad.
BAND_STEP_RAD = math.radians(1.0)
#: Altitude spacing at which the sun-synchronous revisit is evaluated for the grid, m.
SSO_GRID_STEP_M = 20e3


@dataclass(frozen=True)
class Bound:
    """One requirement's bound: ``limit`` names what it bounds, e.g. ``altitude_max_km``."""

    constraint: str
    limit: str
    value: float | None
    rule: str


@dataclass(frozen=True)
class Check:
    """A requirement evaluated on one orbit: ``value`` against ``limit`` (``sense`` is the
    relation that must hold, ``value <= limit`` or ``value >= limit``)."""

    constraint: str
    value: float
    sense: str
    limit: float
    unit: str

    @property
    def ok(self) -> bool:
        return self.value <= self.limit if self.sense == "<=" else self.value >= self.limit


@dataclass(frozen=True)
class OrbitAssessment:
    """Everything the requirements depend on, for one circular orbit (SI, rad)."""

    altitude_m: float
    inclination_rad: float
    sun_synchronous: bool
    node_local_time_h: float | None
    gsd_pixel_m: float
    gsd_diffraction_m: float
    swath_m: float
    access_half_width_m: float
    lifetime_s: float
    revisit_days: float
    light_fraction: float
    drift_period_days: float
    longest_unlit_days: float
    launch_azimuth_rad: float | None
    checks: tuple[Check, ...]

    @property
    def meets_all(self) -> bool:
        return all(check.ok for check in self.checks)

    @property
    def failed(self) -> list[Check]:
        return [check for check in self.checks if not check.ok]


@dataclass
class MissionWindow:
    """The analysis of one requirements file (altitudes in m, angles in rad)."""

    requirements: RequirementsSpec
    model: Model
    bounds: list[Bound]
    optimum: OrbitAssessment | None
    candidate: OrbitAssessment | None
    #: Altitudes meeting every requirement at the optimum's inclination (lowest, highest).
    altitude_window_m: tuple[float, float] | None
    #: Inclination intervals meeting every requirement, by altitude (m): at the optimum's,
    #: at the top of the altitude window and at the candidate's.
    inclination_windows_rad: dict[float, list[tuple[float, float]]]
    repeat_orbits: list[coverage.RepeatOrbit]
    #: The lowest sun-synchronous orbit meeting every requirement, for comparison.
    sun_synchronous: OrbitAssessment | None
    notes: list[str] = field(default_factory=list)

    @property
    def feasible(self) -> bool:
        return self.optimum is not None


# ------------------------------------------------------------------ requirement models


class Model:
    """The requirements in SI with the vectorised constraint functions of (h, i)."""

    def __init__(self, spec: RequirementsSpec) -> None:
        self.spec = spec
        s = spec.sensor
        self.gsd_m = s.ground_sample_distance_m
        self.pixel_m = s.pixel_pitch_um * 1e-6
        self.focal_m = s.focal_length_m
        self.wavelength_m = s.wavelength_um * 1e-6
        self.aperture_m = s.aperture_m
        self.fov_rad = math.radians(s.field_of_view_deg) if s.field_of_view_deg else None
        self.off_nadir_rad = math.radians(s.max_off_nadir_deg)
        c = spec.coverage
        self.swath_min_m = c.swath_min_km * 1e3 if c.swath_min_km else None
        self.revisit_days = c.revisit_days
        lat = sorted(abs(x) for x in (c.latitude_min_deg, c.latitude_max_deg))
        low = 0.0 if c.latitude_min_deg <= 0.0 <= c.latitude_max_deg else lat[0]
        self.max_latitude_rad = math.radians(lat[1])
        count = max(2, math.ceil(math.radians(lat[1] - low) / BAND_STEP_RAD) + 1)
        self.band_rad = np.radians(np.linspace(low, lat[1], count))
        light = spec.illumination
        self.elevation_limits_rad = (
            math.radians(light.sun_elevation_min_deg),
            math.radians(light.sun_elevation_max_deg),
        )
        self.drift_light = illumination.drifting_light_fraction(
            self.band_rad, *self.elevation_limits_rad
        )
        life = spec.lifetime
        self.lifetime_wanted_s = life.years * lifetime.YEAR_S
        self.ballistic = lifetime.ballistic_coefficient_kg_m2(
            life.mass_kg, life.area_m2, life.drag_coefficient
        )
        self.decay_options = {"reentry_altitude_m": life.reentry_altitude_km * 1e3}
        self.site_latitude_rad = abs(math.radians(spec.launch_site.latitude_deg))
        self.low_m = spec.search.altitude_min_km * 1e3
        self.high_m = spec.search.altitude_max_km * 1e3

    # -- sensor geometry
    def half_fov_rad(self, h):
        if self.fov_rad is not None:
            return np.full(np.shape(h), 0.5 * self.fov_rad)
        assert self.swath_min_m is not None
        return imaging.nadir_angle_of_central_angle(0.5 * self.swath_min_m / WGS84_A_M, h)

    def swath_m(self, h):
        if self.fov_rad is not None:
            return imaging.swath_m(self.fov_rad, h)
        return np.full(np.shape(h), self.swath_min_m)

    def access_angle_rad(self, h):
        return coverage.access_central_angle_rad(h, self.off_nadir_rad, self.half_fov_rad(h))

    # -- inclination bounds
    def inclination_min_rad(self, h):
        """Lowest prograde inclination allowed at h by the latitude band and the site."""
        latitude, _ = coverage.inclination_bounds_for_latitude_rad(
            self.max_latitude_rad, self.access_angle_rad(h)
        )
        return np.maximum(latitude, self.site_latitude_rad)

    # -- revisit
    def drifting_revisit_days(self, h, i):
        """Mean revisit (days) at the band's worst latitude for an orbit that drifts through
        all local times; inf where no band latitude lies inside the track's reach."""
        h, i = np.broadcast_arrays(np.asarray(h, float), np.asarray(i, float))
        width = 2.0 * WGS84_A_M * self.access_angle_rad(h)
        reach = np.minimum(i, math.pi - i)
        worst = np.full(h.shape, -np.inf)
        for latitude, light in zip(self.band_rad, self.drift_light, strict=True):
            revisit = coverage.mean_revisit_days(latitude, i, h, width, light)
            worst = np.where(latitude < reach, np.maximum(worst, revisit), worst)
        return np.where(np.isfinite(worst), worst, np.inf)

    def sun_synchronous_revisit(self, h: float) -> tuple[float, float, float]:
        """(revisit days, best node local time h, light fraction at the worst latitude) of
        the sun-synchronous orbit at altitude h."""
        i = float(secular.sun_synchronous_inclination_rad(WGS84_A_M + h))
        reach = min(i, math.pi - i)
        width = 2.0 * WGS84_A_M * float(self.access_angle_rad(h))
        inside = self.band_rad[self.band_rad < reach]
        if inside.size == 0:
            return math.inf, math.nan, 0.0
        light = np.array(
            [
                illumination.sun_synchronous_light_fraction(
                    latitude, i, NODE_LOCAL_TIMES_H, *self.elevation_limits_rad
                )
                for latitude in inside
            ]
        )  # (latitudes, node times)
        revisit = coverage.mean_revisit_days(inside[:, None], i, h, width, light)
        best = int(np.argmin(revisit.max(axis=0)))
        return (
            float(revisit[:, best].max()),
            float(NODE_LOCAL_TIMES_H[best]),
            float(light[:, best].min()),
        )

    # -- lifetime
    def lifetime_s(self, h: float) -> float:
        return lifetime.lifetime_s(h, self.ballistic, **self.decay_options)

    def lifetime_curve_s(self, h: np.ndarray) -> np.ndarray:
        return lifetime.lifetime_curve_s(h, self.ballistic, **self.decay_options)


# ------------------------------------------------------------------ bounds and window


def altitude_bounds(model: Model) -> dict[str, float | None]:
    """The altitude bounds (m) that do not depend on the inclination."""
    bounds: dict[str, float | None] = {
        "gsd_pixel": imaging.altitude_max_pixel_m(model.gsd_m, model.pixel_m, model.focal_m),
        "gsd_diffraction": imaging.altitude_max_diffraction_m(
            model.gsd_m, model.wavelength_m, model.aperture_m
        ),
        "atmosphere_model": model.high_m,
        "lifetime": lifetime.altitude_for_lifetime_m(
            model.lifetime_wanted_s,
            model.ballistic,
            model.low_m,
            model.high_m,
            **model.decay_options,
        ),
        "swath": None,
    }
    if model.fov_rad is not None and model.swath_min_m is not None:
        bounds["swath"] = lifetime.first_holding(
            lambda h: model.swath_min_m - float(model.swath_m(h)), model.low_m, model.high_m, 1.0
        )
    return bounds


def _lowest_drifting_altitude(model: Model, low: float, high: float) -> float | None:
    """Lowest altitude in [low, high] whose lowest allowed inclination meets the revisit."""
    if model.revisit_days is None:
        return low

    def excess(h: float) -> float:
        i = float(model.inclination_min_rad(h))
        return float(model.drifting_revisit_days(h, i)) - model.revisit_days

    return lifetime.first_holding(excess, low, high, 1.0)


def _lowest_sun_synchronous_altitude(model: Model, low: float, high: float) -> float | None:
    """Lowest altitude in [low, high] where the sun-synchronous orbit meets the revisit and
    covers the band."""

    def excess(h: float) -> float:
        i = float(secular.sun_synchronous_inclination_rad(WGS84_A_M + h))
        if min(i, math.pi - i) < float(model.inclination_min_rad(h)) - 1e-12:
            return math.inf
        if model.revisit_days is None:
            return -1.0
        return model.sun_synchronous_revisit(h)[0] - model.revisit_days

    # the revisit is not monotone enough near the edges to bracket blindly: scan, then refine
    grid = np.arange(low, high + 1.0, SSO_GRID_STEP_M)
    values = [excess(h) for h in grid]
    for k, value in enumerate(values):
        if value <= 0.0:
            if k == 0:
                return float(grid[0])
            if math.isfinite(values[k - 1]):
                return lifetime.holding_side(excess, grid[k - 1], grid[k], 1.0)
            return float(grid[k])
    return None


def assess(model: Model, altitude_m: float, inclination_rad: float) -> OrbitAssessment:
    """Evaluate every requirement on the circular orbit (altitude_m, inclination_rad)."""
    h, i = float(altitude_m), float(inclination_rad)
    a = WGS84_A_M + h
    i_sso = float(secular.sun_synchronous_inclination_rad(a))
    sun_synchronous = abs(i - i_sso) <= SUN_SYNCHRONOUS_TOLERANCE_RAD
    access = float(model.access_angle_rad(h))
    reach = min(i, math.pi - i)
    inside = model.band_rad[model.band_rad < reach]
    if sun_synchronous:
        revisit, node_time, light = model.sun_synchronous_revisit(h)
        drift_days, unlit_days = math.inf, 0.0
    else:
        revisit = float(model.drifting_revisit_days(h, i))
        node_time = None
        light = float(model.drift_light[model.band_rad < reach].min()) if inside.size else 0.0
        drift = float(secular.local_time_drift_rad_s(a, i))
        drift_days = 2.0 * math.pi / abs(drift) / secular.SOLAR_DAY_S
        unlit = [
            illumination.longest_unlit_fraction(latitude, i, *model.elevation_limits_rad)
            for latitude in inside
        ]
        unlit_days = drift_days * max(unlit, default=1.0)
    try:
        azimuth = coverage.launch_azimuth_rad(i, model.site_latitude_rad)
    except ValueError:
        azimuth = None
    spec = model.spec
    life_s = model.lifetime_s(h)
    swath = float(model.swath_m(h))
    checks = [
        Check(
            "gsd_pixel",
            float(imaging.gsd_pixel_m(h, model.pixel_m, model.focal_m)),
            "<=",
            model.gsd_m,
            "m",
        ),
        Check(
            "gsd_diffraction",
            float(imaging.gsd_diffraction_m(h, model.wavelength_m, model.aperture_m)),
            "<=",
            model.gsd_m,
            "m",
        ),
        Check("lifetime", life_s / lifetime.YEAR_S, ">=", spec.lifetime.years, "years"),
        Check(
            "latitude",
            math.degrees(reach + access),
            ">=",
            math.degrees(model.max_latitude_rad),
            "deg reached",
        ),
        Check(
            "launch_site",
            math.degrees(reach),
            ">=",
            math.degrees(model.site_latitude_rad),
            "deg (inclination, or 180 - inclination)",
        ),
        Check("illumination", light, ">=", 1e-9, "lit fraction of crossings"),
    ]
    if model.swath_min_m is not None:
        checks.append(Check("swath", swath / 1e3, ">=", model.swath_min_m / 1e3, "km"))
    if model.revisit_days is not None:
        checks.append(Check("revisit", revisit, "<=", model.revisit_days, "days"))
    return OrbitAssessment(
        altitude_m=h,
        inclination_rad=i,
        sun_synchronous=sun_synchronous,
        node_local_time_h=node_time,
        gsd_pixel_m=checks[0].value,
        gsd_diffraction_m=checks[1].value,
        swath_m=swath,
        access_half_width_m=access * WGS84_A_M,
        lifetime_s=life_s,
        revisit_days=revisit,
        light_fraction=light,
        drift_period_days=drift_days,
        longest_unlit_days=unlit_days,
        launch_azimuth_rad=azimuth,
        checks=tuple(checks),
    )


def _inclination_windows(model: Model, h: float) -> list[tuple[float, float]]:
    """Inclination intervals (rad) that meet every requirement at altitude h (drifting
    orbits; a sun-synchronous point is added when it meets them)."""
    low = float(model.inclination_min_rad(h))
    windows = []
    if model.revisit_days is None:
        high = math.pi / 2.0
    else:

        def excess(i: float) -> float:
            return float(model.drifting_revisit_days(h, i)) - model.revisit_days

        if excess(low) > 1e-9:
            high = None
        elif excess(math.pi / 2.0) <= 0.0:
            high = math.pi / 2.0
        else:
            high = brentq(excess, low, math.pi / 2.0, xtol=1e-5)
    if high is not None:
        windows.append((low, high))
        # the mirror image: retrograde orbits meet the same geometry
        windows.append((math.pi - high, math.pi - low))
    i_sso = float(secular.sun_synchronous_inclination_rad(WGS84_A_M + h))
    if assess(model, h, i_sso).meets_all and not any(a <= i_sso <= b for a, b in windows):
        windows.append((i_sso, i_sso))
    return _merge(sorted(windows))


def _merge(windows: list[tuple[float, float]]) -> list[tuple[float, float]]:
    merged: list[tuple[float, float]] = []
    for low, high in windows:
        if merged and low <= merged[-1][1] + 1e-9:
            merged[-1] = (merged[-1][0], max(merged[-1][1], high))
        else:
            merged.append((low, high))
    return merged


def analyse(spec: RequirementsSpec) -> MissionWindow:
    """The window, the bounds, the optimum and (if the file names one) the candidate."""
    model = Model(spec)
    alt = altitude_bounds(model)
    upper = min(
        v for k, v in alt.items() if k in ("gsd_pixel", "gsd_diffraction", "atmosphere_model")
    )
    lower_parts = [model.low_m] + [alt[k] for k in ("lifetime", "swath") if alt[k] is not None]
    lower = max(lower_parts)
    notes = []
    if alt["lifetime"] is None:
        notes.append("no altitude up to the top of the search lasts the lifetime wanted")
    if model.swath_min_m is not None and model.fov_rad is not None and alt["swath"] is None:
        notes.append("the field of view gives less than the swath wanted at every altitude")
    impossible = alt["lifetime"] is None or (
        model.swath_min_m is not None and model.fov_rad is not None and alt["swath"] is None
    )
    if np.any(model.drift_light <= 0.0):
        bad = math.degrees(float(model.band_rad[np.argmin(model.drift_light)]))
        notes.append(f"the sun never meets the elevation limits at latitude {bad:.0f} deg")
    optimum = sun_synchronous = None
    if not impossible and lower <= upper:
        drifting = _lowest_drifting_altitude(model, lower, upper)
        sun_sync = _lowest_sun_synchronous_altitude(model, lower, upper)
        if sun_sync is not None:
            i_sso = float(secular.sun_synchronous_inclination_rad(WGS84_A_M + sun_sync))
            sun_synchronous = assess(model, sun_sync, i_sso)
        if drifting is not None:
            optimum = assess(model, drifting, float(model.inclination_min_rad(drifting)))
        if sun_synchronous is not None and (
            optimum is None or sun_synchronous.altitude_m < optimum.altitude_m
        ):
            optimum = sun_synchronous
    elif lower > upper:
        notes.append(
            f"the lower altitude bounds ({lower / 1e3:.1f} km) lie above the upper ones "
            f"({upper / 1e3:.1f} km)"
        )
    repeats: list[coverage.RepeatOrbit] = []
    altitude_window = None
    inclination_windows: dict[float, list[tuple[float, float]]] = {}
    if optimum is not None:
        i_opt = optimum.inclination_rad
        # At the optimum's inclination every lower bound keeps holding above the optimum
        # (sensor reach, lifetime and swath grow with h, the revisit falls), so the window
        # runs from it to the lowest upper bound; a sun-synchronous one follows i_sso(h).
        altitude_window = (optimum.altitude_m, upper)
        levels = [optimum.altitude_m + 1.0, upper - 1.0]  # 1 m inside the bounds
        if spec.candidate is not None and lower <= spec.candidate.altitude_km * 1e3 <= upper:
            levels.append(spec.candidate.altitude_km * 1e3)
        inclination_windows = {h: _inclination_windows(model, h) for h in sorted(set(levels))}
        if spec.repeat.max_days:
            inclination = (
                (lambda a: float(secular.sun_synchronous_inclination_rad(a)))
                if optimum.sun_synchronous
                else i_opt
            )
            repeats = coverage.repeat_orbits(*altitude_window, inclination, spec.repeat.max_days)
            if spec.repeat.required:
                if repeats:
                    optimum = assess(model, repeats[0].altitude_m, repeats[0].inclination_rad)
                else:
                    notes.append(
                        f"no repeat ground track of at most {spec.repeat.max_days} days lies in "
                        "the window"
                    )
                    optimum = None
    bounds = _bounds(model, alt, optimum)
    candidate = None
    if spec.candidate is not None:
        candidate = assess(
            model, spec.candidate.altitude_km * 1e3, math.radians(spec.candidate.inclination_deg)
        )
    return MissionWindow(
        spec,
        model,
        bounds,
        optimum,
        candidate,
        altitude_window,
        inclination_windows,
        repeats,
        sun_synchronous,
        notes,
    )


def _bounds(model: Model, alt: dict[str, float | None], optimum: OrbitAssessment | None):

    def km(value: float | None) -> float | None:
        return None if value is None else value / 1e3

    spec = model.spec
    bounds = [
        Bound("gsd_pixel", "altitude_max_km", km(alt["gsd_pixel"]), "h <= GSD f / p"),
        Bound(
            "gsd_diffraction",
            "altitude_max_km",
            km(alt["gsd_diffraction"]),
            "h <= GSD D / (1.22 lambda)",
        ),
        Bound(
            "atmosphere_model",
            "altitude_max_km",
            km(alt["atmosphere_model"]),
            "USSA1976 (and the search) end at 1000 km",
        ),
        Bound(
            "lifetime",
            "altitude_min_km",
            km(alt["lifetime"]),
            f"decay to {spec.lifetime.reentry_altitude_km:.0f} km takes >= "
            f"{spec.lifetime.years} years, da/dt = -rho sqrt(mu a) Cd A / m",
        ),
        Bound(
            "launch_site",
            "inclination_min_deg",
            math.degrees(model.site_latitude_rad),
            "i >= |site latitude| for a direct ascent",
        ),
    ]
    light = spec.illumination
    bounds.append(
        Bound(
            "illumination",
            "lit_fraction_of_crossings",
            float(model.drift_light.min()),
            f"year-mean share of local times with the sun {light.sun_elevation_min_deg:g} to "
            f"{light.sun_elevation_max_deg:g} deg high, worst band latitude (drifting node)",
        )
    )
    if model.swath_min_m is not None and model.fov_rad is not None:
        bounds.append(
            Bound(
                "swath", "altitude_min_km", km(alt["swath"]), "2 R lambda(FOV / 2) >= swath wanted"
            )
        )
    if optimum is not None:
        h = optimum.altitude_m
        latitude, _ = coverage.inclination_bounds_for_latitude_rad(
            model.max_latitude_rad, model.access_angle_rad(h)
        )
        bounds.append(
            Bound(
                "latitude",
                "inclination_min_deg",
                math.degrees(float(latitude)),
                f"i >= max latitude - sensor reach at {h / 1e3:.1f} km",
            )
        )
        if model.revisit_days is not None and not optimum.sun_synchronous:
            i = optimum.inclination_rad
            h_rev = lifetime.first_holding(
                lambda x: float(model.drifting_revisit_days(x, i)) - model.revisit_days,
                model.low_m,
                model.high_m,
                1.0,
            )
            bounds.append(
                Bound(
                    "revisit",
                    "altitude_min_km",
                    km(h_rev),
                    f"mean revisit in light <= {model.revisit_days} days at "
                    f"i = {math.degrees(i):.2f} deg",
                )
            )
    return bounds
