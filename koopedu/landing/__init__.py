"""Landing (thesis 3.7): the fuel-optimal reference and the scoring of landings.

- :func:`fuel_optimal`: minimum-fuel landing with free final time by convex optimization
  (lossless convexification, successive convexification of drag), checked on the
  nonlinear model; :func:`bang_bang`: the exact 1-D solution (lowest, then full thrust).
  Both return a :class:`LandingPlan`.
- :class:`KoopmanLandingMPC` and :func:`land`: a Koopman MPC that lands, and
  :func:`run_campaign` over dispersed starts; one idea per module: ``lift`` (coordinates
  and lift), ``model`` (data and EDMD fit), ``koopman_socp`` (the SOCP, pure functions),
  ``horizon`` (time-to-go rule), ``controller``, ``campaign`` (``koopman`` gathers them).
- :mod:`~koopedu.landing.vehicles`: a second vehicle, the Mars lander of Acikmese and
  Ploen (2007), with a start that must divert.
- :func:`score`: touchdown speed, miss distance, fuel, fuel gap to the optimum, success
  (a :class:`LandingReport`); :func:`dispersed_initial_states` and
  :func:`campaign_summary` for dispersion campaigns.

The plant and its run record live in :mod:`koopedu.systems.lander`
(:class:`~koopedu.systems.lander.LandingRun`, re-exported here).
"""

from ..systems.lander import EVENTS, LandingRun
from . import vehicles
from .koopman import (
    CampaignResult,
    KoopmanLandingMPC,
    LanderLift,
    fit_landing_model,
    fuel_from_slack,
    horizon_schedule,
    land,
    landing_data,
    landing_envelope,
    log_mass_state,
    optimum_for,
    physical_state,
    run_campaign,
    time_to_go_range,
)
from .reference import LandingPlan, bang_bang, fuel_optimal
from .scoring import (
    MISS_LIMIT,
    SPEED_LIMIT,
    CampaignSummary,
    LandingReport,
    campaign_summary,
    dispersed_initial_states,
    score,
)
from .vertical_convex import vertical_socp

__all__ = [
    # the plant's record and the references
    "EVENTS", "LandingRun", "LandingPlan", "fuel_optimal", "bang_bang", "vertical_socp",
    # scoring and campaigns
    "LandingReport", "score", "CampaignSummary", "campaign_summary",
    "dispersed_initial_states", "SPEED_LIMIT", "MISS_LIMIT",
    # the Koopman MPC lander (koopman.py)
    "log_mass_state", "physical_state", "LanderLift", "landing_envelope", "landing_data",
    "fit_landing_model", "horizon_schedule", "time_to_go_range", "fuel_from_slack",
    "KoopmanLandingMPC", "land",
    "CampaignResult", "optimum_for", "run_campaign",
    # a second vehicle
    "vehicles",
]
