"""The error both optimal-control methods raise when a solve does not converge, and what
a failed solve may raise."""

from __future__ import annotations

import numpy as np
from ascentgym.envs.physics.integrators import IntegrationError


class NotConvergedError(RuntimeError):
    """A solver did not meet its conditions; carries its residuals, the unknowns it stopped
    at, where the solver counts them its iterations (else -1), and ``progress``: how far it
    got (the continuation's last converged step, or the stage that failed)."""

    def __init__(
        self,
        message: str,
        residuals: np.ndarray,
        unknowns: np.ndarray,
        iterations: int = -1,
        progress: str = "",
    ) -> None:
        self.residuals, self.unknowns, self.iterations = residuals, unknowns, iterations
        self.progress = progress
        super().__init__(f"{message}; residuals {np.array2string(residuals, precision=3)}")


#: What a failed solve raises: not converged, a problem the method cannot take (ValueError,
#: e.g. a fairing jettisoned at an altitude), a flight out of the models' range
#: (ValueError, e.g. a guess flown below the atmosphere's floor; IntegrationError) or a
#: floating-point overflow.
SOLVE_FAILURES = (NotConvergedError, ValueError, IntegrationError, ArithmeticError)
