"""Bounds on a plan's thrust pitch: a guidance law's command range, for the direct method."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PitchBounds:
    """Bounds on the thrust's pitch while burning: ``low_rad <= pitch - reference <=
    high_rad``, the pitch above the local horizontal (rad) and the reference 0 or, with
    ``relative_to_air``, the flight-path angle of the air-relative velocity on the
    scenario's air (:meth:`AscentDynamics.air_flight_path_angle`): an env's action range
    (``envs.spaces.ActionMap``), so that a plan asks for no pitch the env would clip."""

    low_rad: float
    high_rad: float
    relative_to_air: bool = False

    def __post_init__(self) -> None:
        if not self.low_rad < self.high_rad:
            raise ValueError(f"low_rad must be below high_rad, got {self.low_rad}, {self.high_rad}")
