"""Tests of the data-file schema and experiment loading (ascentgym.envs.config, physics.schema).

Every bad file is a copy of the packaged default experiment, vehicle and mission written into
``tmp_path`` with one change. The error must name the file that holds the mistake, the dotted
key as the user would write it, and a reason.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from ascentgym.envs.config import ExperimentSpec, load_experiment, parse_override
from ascentgym.envs.physics.schema import ConfigError
from ascentgym.experiments import DEFAULT_EXPERIMENT, EXPERIMENTS_DIR

VEHICLE_REF = "vehicles/imaging_3stage.toml"
MISSION_REF = "missions/imaging_500km_40deg.toml"


def _text(relative: str) -> str:
    return (EXPERIMENTS_DIR / relative).read_text()


@pytest.fixture
def files(tmp_path: Path):
    """A writable copy of the default experiment: returns a function that writes the three
    files (optionally modified) and gives their paths."""

    def write(
        experiment: str | None = None, vehicle: str | None = None, mission: str | None = None
    ) -> dict[str, Path]:
        paths = {
            "experiment": tmp_path / "experiment.toml",
            "vehicle": tmp_path / VEHICLE_REF,
            "mission": tmp_path / MISSION_REF,
        }
        paths["vehicle"].parent.mkdir(exist_ok=True)
        paths["mission"].parent.mkdir(exist_ok=True)
        paths["experiment"].write_text(
            experiment if experiment is not None else DEFAULT_EXPERIMENT.read_text()
        )
        paths["vehicle"].write_text(vehicle if vehicle is not None else _text(VEHICLE_REF))
        paths["mission"].write_text(mission if mission is not None else _text(MISSION_REF))
        return paths

    return write


def _replace_once(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, f"fixture text {old!r} is not unique in the default file"
    return text.replace(old, new)


def _assert_error(error: ConfigError, path: Path, key: str, reason_pattern: str) -> None:
    """The message reads ``<file>: <dotted key>: <reason>``, with a reason matching the
    pattern (case-insensitive)."""
    message = str(error)
    assert str(path) in message, message
    assert f": {key}: " in message, message
    reason = message.split(f": {key}: ", 1)[1]
    assert reason.strip(), message
    assert re.search(reason_pattern, reason, re.IGNORECASE), message
    assert error.source == str(path)
    assert error.key == key


# ---------------------------------------------------------------------------- good files


def test_default_experiment_loads_and_matches_its_files():
    spec = load_experiment()
    assert isinstance(spec, ExperimentSpec)
    raw = tomllib.loads(DEFAULT_EXPERIMENT.read_text())
    vehicle = tomllib.loads(_text(VEHICLE_REF))
    mission = tomllib.loads(_text(MISSION_REF))
    assert spec.name == raw["name"]
    assert spec.env.control_step_s == raw["env"]["control_step_s"]
    assert spec.dispersions.enabled == raw["dispersions"]["enabled"]
    assert spec.vehicle.name == vehicle["name"]
    assert [s.name for s in spec.vehicle.stages] == [s["name"] for s in vehicle["stages"]]
    for stage, data in zip(spec.vehicle.stages, vehicle["stages"], strict=True):
        assert stage.propellant_kg == data["propellant_mass_kg"]
        assert stage.isp_vac_s == data["isp_vac_s"]
    booster = spec.vehicle.boosters[0]
    assert booster.count == vehicle["boosters"][0]["count"]
    assert booster.thrust_table is not None
    assert list(booster.thrust_table.fraction) == vehicle["boosters"][0]["thrust_table"]["fraction"]
    assert spec.mission.target.altitude_km == mission["target"]["altitude_km"]
    assert spec.mission.launch_site.latitude_deg == mission["launch_site"]["latitude_deg"]


def test_copy_in_tmp_path_loads_like_the_default(files):
    paths = files()
    assert load_experiment(paths["experiment"]) == load_experiment()


def test_integer_is_accepted_for_a_float(files):
    paths = files(
        vehicle=_replace_once(
            _text(VEHICLE_REF), "thrust_vac_n = 400000.0", "thrust_vac_n = 400000"
        )
    )
    thrust = load_experiment(paths["experiment"]).vehicle.stages[0].thrust_vac_n
    assert isinstance(thrust, float) and thrust == 4.0e5


def test_total_mass_is_an_alternative_to_propellant_mass(files):
    paths = files(
        vehicle=_replace_once(
            _text(VEHICLE_REF), "propellant_mass_kg = 16000.0", "total_mass_kg = 17800.0"
        )
    )
    stage = load_experiment(paths["experiment"]).vehicle.stages[0]
    assert stage.propellant_kg == pytest.approx(17800.0 - stage.dry_mass_kg, rel=1e-15)


# ---------------------------------------------------------------------------- vehicle file

VEHICLE_CASES = {
    "unknown key": (
        "isp_vac_s = 275.0",
        'isp_vac_s = 275.0\ncolour = "red"',
        "stages[0].colour",
        r"unknown",
    ),
    "string for a number": (
        "thrust_vac_n = 400000.0",
        'thrust_vac_n = "400000.0"',
        "stages[0].thrust_vac_n",
        r"number.*string|string.*number",
    ),
    "bool for a number": (
        "isp_vac_s = 275.0",
        "isp_vac_s = true",
        "stages[0].isp_vac_s",
        r"number.*bool|bool.*number",
    ),
    "missing required key": (
        "isp_vac_s = 290.0\n",
        "",
        "stages[1].isp_vac_s",
        r"missing|required",
    ),
    "negative dry mass": (
        "dry_mass_kg = 1800.0",
        "dry_mass_kg = -1800.0",
        "stages[0].dry_mass_kg",
        r"at least|>=|non-?negative",
    ),
    "negative payload": (
        "payload_mass_kg = 225.0",
        "payload_mass_kg = -225.0",
        "payload_mass_kg",
        r"at least|>=|non-?negative",
    ),
    "zero isp": (
        "isp_vac_s = 315.0",
        "isp_vac_s = 0.0",
        "stages[2].isp_vac_s",
        r"greater than|positive|> ?0",
    ),
    "negative isp": (
        "isp_vac_s = 265.0",
        "isp_vac_s = -265.0",
        "boosters[0].isp_vac_s",
        r"greater than|positive|> ?0",
    ),
    "dry mass above total mass": (
        "propellant_mass_kg = 16000.0",
        "total_mass_kg = 1000.0",
        "stages[0].dry_mass_kg",
        r"total",
    ),
    "both propellant and total mass": (
        "propellant_mass_kg = 4500.0",
        "propellant_mass_kg = 4500.0\ntotal_mass_kg = 5000.0",
        "stages[1].propellant_mass_kg",
        r"exactly one|total_mass_kg",
    ),
    "negative thrust-table fraction": (
        "fraction = [1.05, 1.0, 0.95, 1.0]",
        "fraction = [1.05, -1.0, 0.95, 1.0]",
        "boosters[0].thrust_table.fraction",
        r"at least|>=|non-?negative",
    ),
    "unknown key in the fairing table": (
        "mass_kg = 150.0",
        "mass_kg = 150.0\ncolour = 1",
        "fairing.colour",
        r"unknown",
    ),
    "zero fairing mass": (
        "mass_kg = 150.0",
        "mass_kg = 0.0",
        "fairing.mass_kg",
        r"greater than|positive|> ?0",
    ),
}


# ---------------------------------------------------------------------------- mission file

ELEMENTS_TARGET = """[target]
kind = "elements"
inclination_deg = 40.0
semi_major_axis_km = 7000.0
eccentricity = {e}
raan_deg = 10.0
argp_deg = 20.0
"""

MISSION_CASES = {
    "missing latitude": (
        "latitude_deg = 28.5\n",
        "",
        "launch_site.latitude_deg",
        r"missing|required",
    ),
    "latitude above 90": (
        "latitude_deg = 28.5",
        "latitude_deg = 95.0",
        "launch_site.latitude_deg",
        r"at most|<=",
    ),
    "unknown target kind": (
        'kind = "circular"',
        'kind = "hyperbolic"',
        "target.kind",
        r"one of",
    ),
    "string for the inclination": (
        "inclination_deg = 40.0",
        'inclination_deg = "40"',
        "target.inclination_deg",
        r"number",
    ),
    "negative air-launch speed": (
        "[tolerances]",
        "[air_launch]\naltitude_m = 12000.0\nground_speed_mps = -10.0\nheading_deg = 90.0\n\n"
        "[tolerances]",
        "air_launch.ground_speed_mps",
        r"at least",
    ),
    "unknown section": (
        "[ascent]",
        "[ascnet]\nmax_time_s = 10.0\n\n[ascent]",
        "ascnet",
        r"unknown",
    ),
}


# Impossible values (issue 17): each bound comes from physics or the integrator's needs,
# and the reason is in the message. The default vehicle: stage 1 burns 107.9 s, the two
# boosters 43.3 s; lift-off 31 145 kg, 616 kN at sea level against 305 kN of weight.
_TABLE = "thrust_table = { time_s = [0.0, 5.0, 20.0, 30.0], fraction = [1.05, 1.0, 0.95, 1.0] }"
_MACH = "mach = [0.0, 0.5, 0.8, 1.0, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0]"
_CD = "drag_coefficient = [0.30, 0.28, 0.32, 0.45, 0.50, 0.45, 0.38, 0.30, 0.25, 0.22]"
_BOOSTER_START = "ignition_time_s = 0.0"
_STAGE1_NOZZLE = "nozzle_exit_area_m2 = 0.90"
_BOOSTER_NOZZLE = "nozzle_exit_area_m2 = 0.35"
_STAGE1_THRUST = "thrust_vac_n = 400000.0"
_TOO_BIG = r"launch(er| vehicle)|rocket engine"
VEHICLE_CASES.update({
    "boosters ignite after the first stage separated": (
        _BOOSTER_START, "ignition_time_s = 200.0", "boosters[0].ignition_time_s",
        r"ignites.*after the first stage",
    ),
    "boosters ignite long after the first stage separated": (
        _BOOSTER_START, "ignition_time_s = 1.0e5", "boosters[0].ignition_time_s",
        r"ignites.*after the first stage",
    ),
    "boosters burn past the first stage's separation": (
        _BOOSTER_START, "ignition_time_s = 100.0", "boosters[0].separation_delay_s",
        r"separates.*after the first stage",
    ),
    "boosters separate after a long delay": (
        "count = 2", "count = 2\nseparation_delay_s = 500.0", "boosters[0].separation_delay_s",
        r"separates.*after the first stage",
    ),
    "thrust table ends at zero before the propellant is spent": (
        _TABLE, _TABLE.replace("0.95, 1.0]", "0.95, 0.0]"), "boosters[0].thrust_table.fraction",
        r"reaches zero before the propellant is spent",
    ),
    "thrust table falls to zero early": (
        _TABLE, _TABLE.replace("[1.05, 1.0, 0.95, 1.0]", "[1.0, 0.5, 0.0, 0.0]"),
        "boosters[0].thrust_table.fraction", r"reaches zero before the propellant",
    ),
    "thrust table with one point": (
        _TABLE, "thrust_table = { time_s = [0.0], fraction = [1.0] }",
        "boosters[0].thrust_table.fraction", r"at least two",
    ),
    "thrust table that is empty": (
        _TABLE, "thrust_table = { time_s = [], fraction = [] }",
        "boosters[0].thrust_table.fraction", r"at least two",
    ),
    "thrust table not starting at ignition": (
        _TABLE, _TABLE.replace("[0.0, 5.0", "[1.0, 5.0"), "boosters[0].thrust_table.time_s",
        r"start at 0",
    ),
    "thrust table with unsorted times": (
        _TABLE, _TABLE.replace("5.0, 20.0", "20.0, 5.0"), "boosters[0].thrust_table.time_s",
        r"increase",
    ),
    "thrust table all zero": (
        _TABLE, _TABLE.replace("[1.05, 1.0, 0.95, 1.0]", "[0.0, 0.0, 0.0, 0.0]"),
        "boosters[0].thrust_table.fraction", r"positive",
    ),
    "Cd table empty": (
        f"{_MACH}\n{_CD}", "mach = []\ndrag_coefficient = []", "aero.mach", r"at least one",
    ),
    "Cd table unsorted": (
        _MACH, _MACH.replace("0.5, 0.8", "0.8, 0.5"), "aero.mach", r"increase",
    ),
    "Cd table with a repeated Mach number": (
        _MACH, _MACH.replace("0.5, 0.8", "0.5, 0.5"), "aero.mach", r"increase",
    ),
    "Cd table with a negative Mach number": (
        _MACH, _MACH.replace("[0.0,", "[-1.0,"), "aero.mach", r"at least 0",
    ),
    "Cd table shorter than its Mach table": (
        _CD, _CD.replace("0.25, 0.22]", "0.25]"), "aero.drag_coefficient", r"as many",
    ),
    "negative drag coefficient": (
        _CD, _CD.replace("[0.30,", "[-0.30,"), "aero.drag_coefficient", r"at least 0",
    ),
    "first-stage nozzle so large sea-level thrust is negative": (
        _STAGE1_NOZZLE, "nozzle_exit_area_m2 = 5.0", "stages[0].nozzle_exit_area_m2",
        r"sea-level thrust.*not positive",
    ),
    "booster nozzle so large sea-level thrust is negative": (
        _BOOSTER_NOZZLE, "nozzle_exit_area_m2 = 2.0", "boosters[0].nozzle_exit_area_m2",
        r"sea-level thrust.*not positive",
    ),
    "lift-off thrust below weight (heavy payload)": (
        "payload_mass_kg = 225.0", "payload_mass_kg = 40000.0", "stages[0].thrust_vac_n",
        r"lift-off thrust.*not above the lift-off weight",
    ),
    "lift-off thrust below weight (heavy first stage)": (
        "dry_mass_kg = 1800.0", "dry_mass_kg = 40000.0", "stages[0].thrust_vac_n",
        r"lift-off thrust.*not above the lift-off weight",
    ),
    "lift-off thrust below weight (heavy boosters)": (
        "dry_mass_kg = 400.0", "dry_mass_kg = 20000.0", "stages[0].thrust_vac_n",
        r"lift-off thrust.*not above",
    ),
    "payload of 1e9 kg": (
        "payload_mass_kg = 225.0", "payload_mass_kg = 1.0e9", "payload_mass_kg", _TOO_BIG,
    ),
    "payload of 1e300 kg": (
        "payload_mass_kg = 225.0", "payload_mass_kg = 1.0e300", "payload_mass_kg", _TOO_BIG,
    ),
    "infinite payload": (
        "payload_mass_kg = 225.0", "payload_mass_kg = inf", "payload_mass_kg", r"finite",
    ),
    "NaN payload": (
        "payload_mass_kg = 225.0", "payload_mass_kg = nan", "payload_mass_kg", r"finite",
    ),
    "thrust of 1e12 N": (
        _STAGE1_THRUST, "thrust_vac_n = 1.0e12", "stages[0].thrust_vac_n", _TOO_BIG,
    ),
    "thrust of 1e300 N": (
        _STAGE1_THRUST, "thrust_vac_n = 1.0e300", "stages[0].thrust_vac_n", _TOO_BIG,
    ),
    "propellant of 1e9 kg": (
        "propellant_mass_kg = 16000.0", "propellant_mass_kg = 1.0e9",
        "stages[0].propellant_mass_kg", _TOO_BIG,
    ),
    "burn too short to resolve": (
        "propellant_mass_kg = 1000.0", "propellant_mass_kg = 0.001", "stages[2].thrust_vac_n",
        r"shorter than 0.001 s",
    ),
    "zero thrust": (_STAGE1_THRUST, "thrust_vac_n = 0.0", "stages[0].thrust_vac_n", r"greater"),
    "zero booster count": ("count = 2", "count = 0", "boosters[0].count", r"at least 1"),
    "duplicate stage names": ('name = "stage2"', 'name = "stage1"', "stages", r"unique"),
    "fairing with both jettison rules": (
        "jettison_time_s = 130.0", "jettison_time_s = 130.0\njettison_altitude_km = 100.0",
        "fairing.jettison_time_s", r"exactly one",
    ),
})

_SITE_ALTITUDE = "altitude_m = 0.0"
_INCLINATION = "inclination_deg = 40.0"
_ASCENT_RISE = "vertical_rise_altitude_m = 100.0"
_RELEASE = "[air_launch]\naltitude_m = {m}\nground_speed_mps = 230.0\nheading_deg = 90.0\n\n"
MISSION_CASES.update({
    "launch site below the body's centre": (
        _SITE_ALTITUDE, "altitude_m = -7.0e6", "launch_site.altitude_m",
        r"below the body's centre",
    ),
    "launch site below the 1976 atmosphere": (
        _SITE_ALTITUDE, "altitude_m = -1000.0", "launch_site.altitude_m",
        r"Standard Atmosphere 1976",
    ),
    "target below the launch site": (
        _SITE_ALTITUDE, "altitude_m = 600000.0", "target.altitude_km",
        r"not above the launch site",
    ),
    "target at the launch site's altitude": (
        _SITE_ALTITUDE, "altitude_m = 500000.0", "target.altitude_km",
        r"not above the launch site",
    ),
    "target below the air-launch release": (
        "[tolerances]", _RELEASE.format(m=600000.0) + "[tolerances]", "target.altitude_km",
        r"not above the air-launch release",
    ),
    "inclination below the site's latitude": (
        _INCLINATION, "inclination_deg = 20.0", "target.inclination_deg",
        r"cannot be reached by a direct ascent from latitude 28.5",
    ),
    "equatorial orbit from 28.5 N": (
        _INCLINATION, "inclination_deg = 0.0", "target.inclination_deg", r"direct ascent",
    ),
    "retrograde inclination beyond 180 - latitude": (
        _INCLINATION, "inclination_deg = 160.0", "target.inclination_deg",
        r"\[28.5, 151.5\] deg",
    ),
    "inclination below a southern site's latitude": (
        "latitude_deg = 28.5", "latitude_deg = -45.0", "target.inclination_deg",
        r"latitude -45.0",
    ),
    "horizontal target on a round body": (
        'kind = "circular"', 'kind = "horizontal"\nhorizontal_speed_mps = 7600.0', "target.kind",
        r"needs a flat body",
    ),
    "circular target over a flat body": (
        'model = "wgs84"', 'model = "flat"\ngravity_mps2 = 9.8', "target.kind", r"no orbits",
    ),
    "elements target with its semi-major axis inside the body": (
        "[target]\nkind = \"circular\"\naltitude_km = 500.0",
        "[target]\nkind = \"elements\"\nsemi_major_axis_km = 6000.0\neccentricity = 0.0\n"
        "raan_deg = 0.0\nargp_deg = 0.0",
        "target.semi_major_axis_km", r"hits the body",
    ),
    "elements target with its perigee inside the body": (
        "[target]\nkind = \"circular\"\naltitude_km = 500.0",
        "[target]\nkind = \"elements\"\nsemi_major_axis_km = 7000.0\neccentricity = 0.2\n"
        "raan_deg = 0.0\nargp_deg = 0.0",
        "target.semi_major_axis_km", r"perigee radius .* 5600.000 km",
    ),
    "time limit shorter than one control step": (
        "max_time_s = 1200.0", "max_time_s = 0.5", "ascent.max_time_s",
        r"shorter than one control step",
    ),
    "vertical rise lasting past the last burnout": (
        _ASCENT_RISE, _ASCENT_RISE + "\nvertical_rise_time_s = 10000.0",
        "ascent.vertical_rise_time_s", r"does not end before the last burnout",
    ),
    "vertical rise to an altitude never reached": (
        _ASCENT_RISE, "vertical_rise_altitude_m = 1.0e9", "ascent.vertical_rise_altitude_m",
        r"cannot be reached before the last burnout",
    ),
    "wind table with unsorted altitudes": (
        'model = "ussa1976"',
        'model = "ussa1976"\nwind = { altitude_km = [0.0, 10.0, 5.0], speed_mps = [0.0, 20.0, '
        "10.0], direction_from_deg = [0.0, 0.0, 0.0] }",
        "atmosphere.wind.altitude_km", r"increase",
    ),
    "wind table that is empty": (
        'model = "ussa1976"',
        'model = "ussa1976"\nwind = { altitude_km = [], speed_mps = [], direction_from_deg = [] }',
        "atmosphere.wind.speed_mps", r"equal lengths",
    ),
    "wind table of unequal lengths": (
        'model = "ussa1976"',
        'model = "ussa1976"\nwind = { altitude_km = [0.0, 10.0], speed_mps = [0.0], '
        "direction_from_deg = [0.0, 0.0] }",
        "atmosphere.wind.speed_mps", r"equal lengths",
    ),
    "negative wind speed": (
        'model = "ussa1976"',
        'model = "ussa1976"\nwind = { altitude_km = [0.0, 10.0], speed_mps = [0.0, -5.0], '
        "direction_from_deg = [0.0, 0.0] }",
        "atmosphere.wind.speed_mps", r"at least 0",
    ),
    "zero time limit": ("max_time_s = 1200.0", "max_time_s = 0.0", "ascent.max_time_s", r"greater"),
    "zero perigee tolerance": ("perigee_km = 5.0", "perigee_km = 0.0", "tolerances.perigee_km",
                               r"greater"),
    "flat body without gravity": (
        'model = "wgs84"', 'model = "flat"', "body.gravity_mps2", r"needs gravity_mps2",
    ),
    "negative target altitude": (
        "altitude_km = 500.0", "altitude_km = -500.0", "target.altitude_km", r"greater",
    ),
})

DATA_FILE_CASES = [("vehicle", case) for case in sorted(VEHICLE_CASES)] + [
    ("mission", case) for case in sorted(MISSION_CASES)
]


@pytest.mark.parametrize(("part", "case"), DATA_FILE_CASES)
def test_bad_data_file_names_that_file_key_and_reason(files, part, case):
    cases, reference = (
        (VEHICLE_CASES, VEHICLE_REF) if part == "vehicle" else (MISSION_CASES, MISSION_REF)
    )
    old, new, key, reason = cases[case]
    paths = files(**{part: _replace_once(_text(reference), old, new)})
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"])
    _assert_error(caught.value, paths[part], key, reason)
    # The mistake is in the data file, not in the experiment that refers to it.
    assert f"{paths['experiment']}:" not in str(caught.value)


def test_an_air_launched_vehicle_cannot_leave_the_pad(files):
    """Pegasus XL's first stage ignites 5 s after the drop: from the ground, nothing burns."""
    paths = files(vehicle=_text("vehicles/pegasus_xl.toml"))
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"])
    _assert_error(caught.value, paths["vehicle"], "stages[0].coast_before_s",
                  r"nothing ignites at lift-off.*\[air_launch\]")


@pytest.mark.parametrize("eccentricity", [1.0, 1.5])
def test_eccentricity_of_one_or_more_is_rejected(files, eccentricity):
    mission = _text(MISSION_REF)
    start = mission.index("[target]")
    end = mission.index("[launch_site]")
    mission = mission[:start] + ELEMENTS_TARGET.format(e=eccentricity) + "\n" + mission[end:]
    paths = files(mission=mission)
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"])
    _assert_error(caught.value, paths["mission"], "target.eccentricity", r"less than|< ?1")


def test_elliptic_elements_target_loads(files):
    mission = _text(MISSION_REF)
    start, end = mission.index("[target]"), mission.index("[launch_site]")
    paths = files(mission=mission[:start] + ELEMENTS_TARGET.format(e=0.01) + "\n" + mission[end:])
    target = load_experiment(paths["experiment"]).mission.target
    assert target.kind == "elements" and target.eccentricity == 0.01


# ---------------------------------------------------------------------------- experiment file

_ENV = tomllib.loads(DEFAULT_EXPERIMENT.read_text())["env"]
_PITCH_MAX_LINE = f"pitch_max_deg = {_ENV['pitch_max_deg']!r}"

EXPERIMENT_CASES = {
    "pitch max equal to pitch min": (
        _PITCH_MAX_LINE,
        f"pitch_max_deg = {_ENV['pitch_min_deg']!r}",
        "env.pitch_max_deg",
        r"pitch_min",
    ),
    "pitch max below pitch min": (
        _PITCH_MAX_LINE,
        f"pitch_max_deg = {_ENV['pitch_min_deg'] - 10.0!r}",
        "env.pitch_max_deg",
        r"pitch_min",
    ),
    "unknown env key": (
        "yaw_action = false",
        "yaw_action = false\nyaw_actoin = true",
        "env.yaw_actoin",
        r"unknown",
    ),
    "bool for the control step": (
        "control_step_s = 1.0",
        "control_step_s = true",
        "env.control_step_s",
        r"number",
    ),
    "negative seed": ("seed = 0", "seed = -1", "seed", r"at least|>="),
    "unknown integrator": (
        'integrator = "rk4"',
        'integrator = "euler"',
        "env.integrator",
        r"one of",
    ),
    "missing name": ('name = "imaging_500km_40deg"\n', "", "name", r"missing|required"),
}


EXPERIMENT_CASES.update({
    "control step of 1e-300 s (an episode never ends)": (
        "control_step_s = 1.0", "control_step_s = 1.0e-300", "env.control_step_s",
        r"at least 0.01.*too many steps",
    ),
    "control step of 1e-7 s (an episode hangs)": (
        "control_step_s = 1.0", "control_step_s = 1.0e-7", "env.control_step_s",
        r"at least 0.01",
    ),
    "control step of a minute and more": (
        "control_step_s = 1.0", "control_step_s = 120.0", "env.control_step_s", r"at most 60",
    ),
    "substep of 1e-300 s": (
        "substep_s = 1.0", "substep_s = 1.0e-300", "env.substep_s", r"at least 0.001.*round-off",
    ),
    "substep of 1e-7 s": (
        "substep_s = 1.0", "substep_s = 1.0e-7", "env.substep_s", r"at least 0.001",
    ),
    "seed of 2^32": ("seed = 0", "seed = 4294967296", "seed", r"2\^32"),
    "seed of 2^64": ("seed = 0", "seed = 18446744073709551616", "seed", r"2\^32"),
    "seed whose copies pass 2^32": (
        "seed = 0", "seed = 4294967290", "seed", r"seed \+ n_envs - 1 = 4294967417",
    ),
    "string seed": ("seed = 0", 'seed = "zero"', "seed", r"integer"),
    "float seed": ("seed = 0", "seed = 1.5", "seed", r"integer"),
    "zero copies": ("n_envs = 128", "n_envs = 0", "ppo.n_envs", r"at least 1"),
    "batch that does not divide the rollout": (
        "n_envs = 128", "n_envs = 3", "ppo.batch_size", r"divide",
    ),
    "discount of zero": ("gamma = 0.999", "gamma = 0.0", "ppo.gamma", r"greater"),
    "learning rate of 2": (
        "learning_rate = 1e-4", "learning_rate = 2.0", "ppo.learning_rate", r"less",
    ),
    "dispersion sigma of one half": (
        "thrust_sigma = 0.01", "thrust_sigma = 0.5", "dispersions.thrust_sigma", r"less than 0.5",
    ),
    "reference starts on every episode": (
        "reference_start_fraction = 0.5", "reference_start_fraction = 1.0",
        "training.reference_start_fraction", r"less than 1",
    ),
})


@pytest.mark.parametrize("case", sorted(EXPERIMENT_CASES))
def test_bad_experiment_file_names_the_experiment_file_key_and_reason(files, case):
    old, new, key, reason = EXPERIMENT_CASES[case]
    paths = files(experiment=_replace_once(DEFAULT_EXPERIMENT.read_text(), old, new))
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"])
    _assert_error(caught.value, paths["experiment"], key, reason)


def test_inline_vehicle_errors_carry_the_vehicle_prefix(files):
    """An inline ``[vehicle]`` table is part of the experiment file: keys are prefixed."""
    vehicle = _replace_once(_text(VEHICLE_REF), "isp_vac_s = 275.0", "isp_vac_s = -1.0")
    body = vehicle.replace("[aero]", "[vehicle.aero]").replace("[fairing]", "[vehicle.fairing]")
    body = body.replace("[[stages]]", "[[vehicle.stages]]").replace(
        "[[boosters]]", "[[vehicle.boosters]]"
    )
    experiment = _replace_once(DEFAULT_EXPERIMENT.read_text(), f'vehicle = "{VEHICLE_REF}"\n', "")
    experiment += "\n[vehicle]\n" + body
    paths = files(experiment=experiment)
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"])
    _assert_error(caught.value, paths["experiment"], "vehicle.stages[0].isp_vac_s", r"greater")


def test_missing_data_file_is_reported(files):
    paths = files(
        experiment=_replace_once(
            DEFAULT_EXPERIMENT.read_text(), VEHICLE_REF, "vehicles/no_such_vehicle.toml"
        )
    )
    with pytest.raises(ConfigError, match=r"no_such_vehicle\.toml.*not found"):
        load_experiment(paths["experiment"])


def test_toml_syntax_error_names_the_file(files):
    paths = files(vehicle=_text(VEHICLE_REF) + "\n[[stages]\n")
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"])
    assert str(paths["vehicle"]) in str(caught.value)
    assert "TOML" in str(caught.value)


# ---------------------------------------------------------------------------- overrides


def test_overrides_apply(files):
    paths = files()
    spec = load_experiment(
        paths["experiment"],
        [
            "env.control_step_s=0.5",
            "dispersions.enabled=true",
            "mission.ascent.max_time_s=60",
            "vehicle.payload_mass_kg=300",
            'env.integrator="rk_gill"',
            "env.integrator=rk_gill",  # a bare word is a string
        ],
    )
    assert spec.env.control_step_s == 0.5
    assert spec.dispersions.enabled is True
    assert spec.mission.ascent.max_time_s == 60.0
    assert spec.vehicle.payload_mass_kg == 300.0
    assert spec.env.integrator == "rk_gill"
    # Everything else is as in the files.
    default = load_experiment(paths["experiment"])
    assert spec.vehicle.stages == default.vehicle.stages
    assert spec.env.pitch_max_deg == default.env.pitch_max_deg


def test_override_of_the_default_experiment():
    spec = load_experiment(None, ["env.control_step_s=0.25"])
    assert spec.env.control_step_s == 0.25
    assert load_experiment().env.control_step_s != 0.25


def test_parse_override_values_are_toml():
    assert parse_override("a.b=0.5") == (["a", "b"], 0.5)
    assert parse_override("a.b=true") == (["a", "b"], True)
    assert parse_override("a.b=[1, 2]") == (["a", "b"], [1, 2])
    assert parse_override("a.b=word") == (["a", "b"], "word")


def test_parse_override_strips_spaces_around_the_equals_sign():
    # The key is stripped, and a TOML value may have spaces around it; a bare word must not
    # keep them either (else `--set "env.integrator = rk_gill"` names an unknown integrator).
    assert parse_override("a.b = 0.5") == (["a", "b"], 0.5)
    assert parse_override("env.integrator = rk_gill") == (["env", "integrator"], "rk_gill")


@pytest.mark.parametrize(
    ("override", "key", "reason"),
    [
        ("env.control_step_s=-0.5", "env.control_step_s", r"at least 0.01"),
        ("env.control_step_s=fast", "env.control_step_s", r"number"),
        ("env.no_such_key=1", "env.no_such_key", r"unknown"),
        ("env.pitch_min_deg=95", "env.pitch_min_deg", r"at most"),
        (
            "training.reference_start_fraction=1.0",
            "training.reference_start_fraction",
            r"less than",
        ),
    ],
)
def test_bad_override_is_reported(files, override, key, reason):
    paths = files()
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"], [override])
    message = str(caught.value)
    # The fault is the override's, not the (valid) file's: the message names the --set.
    assert message.startswith(f"--set {override}: {key}: "), message
    assert re.search(reason, message, re.IGNORECASE), message


def test_override_into_a_data_file_value_is_reported(files):
    paths = files()
    with pytest.raises(ConfigError) as caught:
        load_experiment(paths["experiment"], ["vehicle.payload_mass_kg=-5"])
    message = str(caught.value)
    assert message.startswith("--set vehicle.payload_mass_kg=-5: vehicle.payload_mass_kg: ")
    assert "at least" in message and str(paths["vehicle"]) not in message, message


def test_override_without_equals_sign_is_reported(files):
    paths = files()
    with pytest.raises(ConfigError, match=r"env\.control_step_s.*key\.sub=value"):
        load_experiment(paths["experiment"], ["env.control_step_s"])


def test_override_through_a_value_is_reported(files):
    paths = files()
    with pytest.raises(ConfigError, match=r"seed"):
        load_experiment(paths["experiment"], ["seed.sub=1"])
