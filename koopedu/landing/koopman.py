"""Koopman MPC that lands a rocket (thesis 3.7): the names of the landing controller in one
place.

The pieces live in modules of one idea each, in the order the data flows:

- :mod:`koopedu.landing.lift`: the coordinates xi = [r, v, ln m], the input [a; sigma],
  :class:`LanderLift` and :func:`fuel_from_slack`;
- :mod:`koopedu.landing.model`: the training envelope, :func:`landing_data` and
  :func:`fit_landing_model` (EDMD, (2.37));
- :mod:`koopedu.landing.koopman_socp`: the landing SOCP, assembled by pure functions;
- :mod:`koopedu.landing.horizon`: the shrinking time-to-go rule and its search range;
- :mod:`koopedu.landing.controller`: :class:`KoopmanLandingMPC`;
- :mod:`koopedu.landing.campaign`: :func:`land` and :func:`run_campaign`.

``from koopedu.landing import koopman`` keeps working and gives all of them.
"""

from .campaign import CampaignResult, land, optimum_for, run_campaign
from .controller import KoopmanLandingMPC
from .horizon import horizon_schedule, time_to_go_range
from .koopman_socp import SOCPPlan, solve_socp
from .lift import LanderLift, fuel_from_slack, log_mass_state, physical_state
from .model import fit_landing_model, landing_data, landing_envelope

__all__ = [
    "log_mass_state", "physical_state", "LanderLift", "landing_envelope", "landing_data",
    "fit_landing_model", "horizon_schedule", "time_to_go_range", "fuel_from_slack",
    "SOCPPlan", "solve_socp", "KoopmanLandingMPC", "land", "CampaignResult", "optimum_for",
    "run_campaign",
]
