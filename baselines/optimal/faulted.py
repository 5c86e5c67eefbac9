"""The optimum of a faulted flight: from the state at the fault, to the best orbit left.

A flight flies its (unfaulted) optimum until the fault strikes; nothing could have known
it before. From the state there (:func:`~.replay.replay_directions` of the unfaulted
optimum's steering on the environment's physics), the vehicle flies on as the fault left
it (:meth:`~ascentgym.envs.physics.vehicle.VehicleModel.after_fault`), and the indirect
method solves, in this order, for

1. the mission's target;
2. the mission's ``[rescue]`` orbit (:class:`~ascentgym.envs.physics.specs.RescueSpec`):
   circular at its altitude in the target's plane. For a perigee rescue (any apogee) this
   circular orbit is the least energetic one with that perigee, and for a rescue that
   lets the inclination go the target plane is kept all the same: there the optimum is a
   feasible, not necessarily the best, rescue;

each warm from the unfaulted optimum (:func:`~.indirect_ascent.resolve`), cold from the
state if that fails (:func:`~.indirect_ascent.solve_indirect_from`). A target out of
reach (the last burn would need more propellant than is left) or a solve that fails moves
on to the next orbit; a flight for which neither converges is ``lost``.

A fault before the end of the vertical rise (a group that does not ignite, say) is solved
from the faulted vehicle's own rise; a partial thrust loss during the rise is then taken
as struck at lift-off (the rise lasts a few seconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from ascentgym.baselines.optimal.errors import SOLVE_FAILURES
from ascentgym.baselines.optimal.indirect_ascent import (
    ShootingSolution,
    resolve,
    solve_indirect_from,
)
from ascentgym.baselines.optimal.phases import optimisation_start
from ascentgym.baselines.optimal.replay import replay_directions
from ascentgym.envs.physics.scenario import Scenario, rescue_scenario
from ascentgym.envs.physics.vehicle import Fault, VehicleModel

#: The orbits a faulted optimum tries, best first; ``LOST`` when none is reached.
ORBITS = ("target", "rescue")
LOST = "lost"


@dataclass(frozen=True)
class FaultedOptimum:
    """The optimum of one faulted flight: the ``orbit`` it reaches (:data:`ORBITS` or
    :data:`LOST`), from ``start_state`` (x, y, z, vx, vy, vz, m; SI) at ``start_s`` (s),
    its final mass (kg; NaN when lost), the solution (``None`` when lost) and the solvers'
    messages for the orbits it could not reach."""

    fault: Fault
    orbit: str
    start_s: float
    start_state: np.ndarray
    final_mass_kg: float
    solution: ShootingSolution | None
    messages: tuple[str, ...]


def fault_start(
    unfaulted: ShootingSolution, faulted_vehicle: VehicleModel, fault: Fault
) -> tuple[Scenario, float, np.ndarray]:
    """The scenario flown after the fault, and the time (s) and state it starts from: the
    unfaulted optimum's state at the strike, or the faulted vehicle's own end of the rise
    for a fault that strikes before it."""
    scenario = unfaulted.scenario
    faulted = replace(scenario, vehicle=faulted_vehicle)
    rise_end_s, _ = optimisation_start(scenario)
    if fault.time_s <= rise_end_s:
        start_s, state = optimisation_start(faulted)
        return faulted, start_s, state
    state = replay_directions(scenario, unfaulted.times_s, unfaulted.directions, fault.time_s)
    return replace(faulted, vehicle=faulted_vehicle.after_fault()), fault.time_s, state


def faulted_optimum(
    unfaulted: ShootingSolution, faulted_vehicle: VehicleModel, fault: Fault
) -> FaultedOptimum:
    """The optimum of the flight of ``unfaulted.scenario`` whose vehicle is
    ``faulted_vehicle`` (built with ``fault``), from the state at the fault (module
    docstring). Never raises for an orbit it cannot reach: the answer says ``lost``."""
    messages: list[str] = []
    try:
        scenario, start_s, state = fault_start(unfaulted, faulted_vehicle, fault)
    except SOLVE_FAILURES as error:  # e.g. a vehicle too weak to end its vertical rise
        messages.append(f"start: {error}")
        return FaultedOptimum(fault, LOST, fault.time_s, np.full(7, math.nan), math.nan, None,
                              tuple(messages))
    for orbit, aimed in zip(ORBITS, (scenario, rescue_scenario(scenario)), strict=True):
        if aimed is None:
            continue
        solution = _solved(unfaulted, aimed, start_s, state, orbit, messages)
        if solution is not None:
            return FaultedOptimum(fault, orbit, start_s, state, solution.final_mass_kg,
                                  solution, tuple(messages))
    return FaultedOptimum(fault, LOST, start_s, state, math.nan, None, tuple(messages))


def _solved(
    unfaulted: ShootingSolution,
    scenario: Scenario,
    start_s: float,
    state: np.ndarray,
    orbit: str,
    messages: list[str],
) -> ShootingSolution | None:
    """The indirect optimum of ``scenario`` from ``state`` at ``start_s``: warm from
    ``unfaulted``, else cold; ``None`` (the reasons in ``messages``) when neither works."""
    try:
        return resolve(replace(unfaulted, scenario=scenario), start_s, state)
    except SOLVE_FAILURES as error:
        messages.append(f"{orbit}, warm: {error}")
    try:
        return solve_indirect_from(scenario, start_s, state)
    except SOLVE_FAILURES as error:
        messages.append(f"{orbit}, cold: {error}")
    return None
