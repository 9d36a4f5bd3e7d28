"""Models: any user system via `ControlSystem`, and the course's named models."""

from . import ops
from .base import ControlSystem, rk4_step
from .cartpendulum import CartPendulum, PendulumParams
from .lander import LanderParams, LandingRun, PlanarLander, VerticalLander
from .slowmanifold import SlowManifold
from .vanderpol import VanDerPol

__all__ = ["ops", "ControlSystem", "rk4_step", "CartPendulum", "PendulumParams",
           "SlowManifold", "VanDerPol", "LanderParams", "LandingRun", "PlanarLander",
           "VerticalLander"]
