"""Reference starts for training: the Euler-Lagrange optimum flown in the batched env, one
flight per control step of its first ``training.reference_start_max_s`` seconds.

A fraction of the training episodes starts from these states instead of the pad
(``training.reference_start_fraction``; reference state initialisation, Peng et al.,
"DeepMimic", ACM TOG 37(4), 2018). The policy still commands the pitch itself from there:
the optimum only chooses where some episodes begin, so the value function and the policy
see the states the optimum flies through. Evaluation always starts from the pad.
"""

from __future__ import annotations

import numpy as np
from ascentgym.baselines.guidance.open_loop import pitch_action, solve_open_loop
from ascentgym.envs.config import ExperimentSpec
from ascentgym.envs.task import AscentTask


def reference_flights(spec: ExperimentSpec) -> AscentTask:
    """A batch whose flight ``k`` has flown ``k`` control steps of the indirect optimum's
    open-loop pitch (nominal vehicle, no wind), for ``k`` = 0 .. max_s / control step."""
    nominal = spec.drawing(dispersions=False)
    steps = int(spec.training.reference_start_max_s // spec.env.control_step_s)
    task = AscentTask(nominal, batch=steps + 1)
    task.start([np.random.default_rng(0)] * (steps + 1))  # nominal: nothing is drawn
    replay = solve_open_loop(task.scenario, "indirect").policy
    flight_index = np.arange(steps + 1)
    for k in range(steps):
        task.step(pitch_action(task, replay.times_s, replay.pitch_rad), flight_index > k)
    ended = np.asarray(task.flight.cut_off | task.flight.crashed) | np.asarray(task.violated)
    if ended.any():
        at_s = float(task.flight.t[int(np.argmax(ended))])
        raise ValueError(
            f"training.reference_start_max_s = {spec.training.reference_start_max_s} s: the "
            f"optimum's replay has ended or left the envelope at {at_s:.1f} s"
        )
    return task
