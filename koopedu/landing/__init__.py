"""Landing (thesis 3.7): the fuel-optimal reference and the scoring of landings.

- :func:`fuel_optimal`: minimum-fuel landing with free final time by convex optimization
  (lossless convexification, successive convexification of drag), checked on the
  nonlinear model; :func:`bang_bang`: the exact 1-D solution (lowest, then full thrust).
  Both return a :class:`LandingPlan`.
- :func:`score`: touchdown speed, miss distance, fuel, fuel gap to the optimum, success
  (a :class:`LandingReport`); :func:`dispersed_initial_states` and
  :func:`campaign_summary` for dispersion campaigns.

The plant and its run record live in :mod:`koopedu.systems.lander`
(:class:`~koopedu.systems.lander.LandingRun`, re-exported here).
"""

from ..systems.lander import EVENTS, LandingRun
from .reference import LandingPlan, bang_bang, fuel_optimal
from .score import (
    MISS_LIMIT,
    SPEED_LIMIT,
    CampaignSummary,
    LandingReport,
    campaign_summary,
    dispersed_initial_states,
    score,
)

__all__ = ["EVENTS", "LandingRun", "LandingPlan", "fuel_optimal", "bang_bang",
           "LandingReport", "score", "CampaignSummary", "campaign_summary",
           "dispersed_initial_states", "SPEED_LIMIT", "MISS_LIMIT"]
from .koopman import *  # noqa: E402, F401, F403  (Koopman MPC landing: koopman.__all__)
