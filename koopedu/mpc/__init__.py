"""Model predictive control: the dense (condensed) Koopman MPC of thesis 2.7.3
(2.42)-(2.44), a sparse reference form (2.39), nonlinear MPC baselines (2.41), and MPC
on a bilinear Koopman predictor (one QP per step along the previous plan).

Every controller here follows one protocol, :class:`Controller` (and, for the open-loop
modes, :class:`PredictiveController`), documented in :mod:`koopedu.mpc.protocol`; they
share one validated :class:`TrackingProblem` (:mod:`koopedu.mpc.problem`), and turn
their solver's raw result into an :class:`MPCSolution` with the one function
:func:`settle`.
"""

from . import condense, terminal
from ._common import MPCFailure, MPCSolution, SolverResult, settle
from .bilinear import BilinearMPC
from .condense import prediction_matrices
from .koopman import KoopmanMPC
from .nonlinear import NonlinearMPC
from .offset_free import OffsetFreeMPC
from .output_feedback import OutputFeedbackMPC
from .problem import TrackingProblem
from .protocol import Controller, PredictiveController
from .relinearized import RelinearizedMPC
from .sparse import SparseMPC

__all__ = ["condense", "terminal", "prediction_matrices", "BilinearMPC", "Controller",
           "KoopmanMPC", "MPCFailure", "MPCSolution", "NonlinearMPC", "OffsetFreeMPC",
           "OutputFeedbackMPC", "PredictiveController", "RelinearizedMPC",
           "SolverResult", "SparseMPC", "TrackingProblem", "settle"]
