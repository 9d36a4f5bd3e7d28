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
from . import mpc
from .loop import Run, closed_loop
from .mpc import KoopmanMPC, MPCFailure, MPCSolution, NonlinearMPC, SparseMPC

# --- landing (systems/lander.py, landing/) ---
from . import landing
from .systems.lander import LanderParams, PlanarLander, VerticalLander

# --- course (checks/, plotting.py) ---
from . import checks
from . import plotting  # the notebooks' figures: ke.plotting.<name>
from . import experiments  # unit 03's pendulum experiment, reused by units 04-06

__version__ = "0.1.0"
