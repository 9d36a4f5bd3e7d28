"""The figures the notebooks show, by topic. Each function returns a matplotlib ``Figure``.

- :mod:`~koopedu.plotting.systems`: the cart-pendulum animated, states, phase portraits,
  the convergence of an integrator (units 00-02);
- :mod:`~koopedu.plotting.prediction`: eigenvalues and spectra, free runs, the RBF kernels
  of thesis Table 2.1, the error against the lift dimension (units 01-03);
- :mod:`~koopedu.plotting.control`: tracking, the receding horizon, solve times, the
  controller's belief (units 04-06);
- :mod:`~koopedu.plotting.landing`: landing trajectories, thrust, the time-to-go search
  (unit 07), and a landing animated (:mod:`~koopedu.plotting.landing_player`).

States are rows and time is columns, as everywhere in koopedu. ``import koopedu`` does
not import this subpackage (nor matplotlib): ``ke.plotting`` is loaded on first use.
"""

from .control import plot_belief, plot_receding_horizon, plot_solve_times, plot_tracking
from .landing import plot_landing, plot_landing_thrust, plot_landing_trajectories, plot_t_go_search
from .landing_player import landing_animation, landing_animation_html
from .prediction import (
    plot_angle_range,
    plot_eigenvalues,
    plot_error_vs_n,
    plot_free_run,
    plot_rbf_kernels,
    plot_spectra,
)
from .systems import cart_pendulum_animation, phase_portrait, plot_convergence, plot_states

__all__ = [
    # systems
    "cart_pendulum_animation", "plot_states", "phase_portrait", "plot_convergence",
    # prediction
    "plot_eigenvalues", "plot_spectra", "plot_free_run", "plot_rbf_kernels", "plot_error_vs_n",
    "plot_angle_range",
    # control
    "plot_tracking", "plot_receding_horizon", "plot_solve_times", "plot_belief",
    # landing
    "plot_landing_trajectories", "plot_landing_thrust", "plot_landing", "plot_t_go_search",
    "landing_animation", "landing_animation_html",
]
