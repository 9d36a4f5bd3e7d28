"""Model predictive control: the dense (condensed) Koopman MPC of thesis 2.7.3
(2.42)-(2.44), a sparse reference form (2.39), and nonlinear MPC baselines (2.41).

Every controller here has the interface :func:`koopedu.closed_loop` uses
(``initial_state``, ``control_from``, ``predict_state``, ``output_of``, ``control``);
see :mod:`koopedu.mpc._common`.
"""

from . import condense
from ._common import MPCFailure, MPCSolution
from .condense import prediction_matrices
from .koopman import KoopmanMPC
from .nonlinear import NonlinearMPC
from .sparse import SparseMPC

__all__ = ["condense", "prediction_matrices", "KoopmanMPC", "MPCFailure", "MPCSolution",
           "NonlinearMPC", "SparseMPC"]
