"""Models: any user system via `ControlSystem` (a flow dx/dt = f(x, u)) or
`DiscreteSystem` (a map x+ = F(x, u)), and the course's named models."""

from . import ops
from .base import ControlSystem, System, rk4_step
from .cartpendulum import CartPendulum, PendulumParams
from .dcmotor import DCMotor, DCMotorParams
from .discrete import DiscreteSystem
from .lander import LanderParams, PlanarLander, VerticalLander
from .slowmanifold import SlowManifold, SlowManifoldFlow
from .vanderpol import VanDerPol

__all__ = ["ops", "System", "ControlSystem", "DiscreteSystem", "rk4_step", "CartPendulum",
           "PendulumParams", "SlowManifold", "SlowManifoldFlow", "VanDerPol", "LanderParams",
           "PlanarLander", "VerticalLander", "DCMotor", "DCMotorParams"]
