"""koopedu: Koopman operator theory and model predictive control, from the operator's
definition to landing a rocket. The library under the course notebooks.

Data flows one way (DESIGN.md): system -> signals -> collect -> Snapshots -> lift ->
edmd -> KoopmanPredictor -> KoopmanMPC -> closed_loop -> Run -> metrics and plots.
"""

from . import signals
from ._validation import ShapeError
from .data import Snapshots, collect
from .edmd import KoopmanPredictor, SpectralWarning, edmd, local_linearization
from .lifting import (
    RBF_TABLE,
    IdentityLift,
    Lift,
    PolynomialLift,
    RBFLift,
    StackedLift,
    TrigLift,
    select_centers,
)
from .metrics import rmse, rrmse
from .systems import CartPendulum, ControlSystem, PendulumParams, SlowManifold, VanDerPol, ops

# --- control (mpc/, loop.py) ---

# --- landing (systems/lander.py, landing/) ---

# --- course (checks/, plotting.py) ---
from . import checks

__version__ = "0.1.0"
