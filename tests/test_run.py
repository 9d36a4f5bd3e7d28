"""The one run record (koopedu.run.Run = LandingRun) and the landing helpers that read it."""

import numpy as np
import pytest

import koopedu as ke
from koopedu.run import Run
from koopedu.systems.lander import LandingRun


def test_landing_run_is_the_run_record():
    assert LandingRun is Run is ke.Run and ke.landing.LandingRun is Run
    one = ke.VerticalLander()
    run = one.simulate_until_touchdown([10.0, -1.0, 55_000.0], np.zeros((1, 1)), 0.5,
                                       saturate=False)
    assert isinstance(run, ke.Run) and run.is_landing and run.dt == 0.5
    assert run.solve_time is run.solve_times and run.solve_times.shape == (run.n_steps,)


def test_dispersed_initial_states_takes_seed_none_like_every_seed():
    """One seed helper for the whole library: None draws fresh entropy, an integer or a
    Generator reproduces, anything else names `seed`."""
    X0 = ke.landing.dispersed_initial_states(3)
    assert X0.shape == (5, 3)
    X1 = ke.landing.dispersed_initial_states(3, seed=None)
    assert not np.array_equal(X0, X1)
    np.testing.assert_array_equal(ke.landing.dispersed_initial_states(3, seed=7),
                                  ke.landing.dispersed_initial_states(
                                      3, seed=np.random.default_rng(7)))
    for bad in (-1, 1.5, "x"):
        with pytest.raises(ValueError, match="seed"):
            ke.landing.dispersed_initial_states(3, seed=bad)
