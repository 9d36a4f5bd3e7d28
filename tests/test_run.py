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


def test_from_trajectory_checks_solve_times_and_stores_the_landing():
    one = ke.VerticalLander()
    t = np.array([0.0, 0.1, 0.15])
    x = np.array([[10.0, 5.0, 0.0], [-50.0, -50.0, -50.0], [55_000.0, 54_990.0, 54_985.0]])
    u = np.full((1, 2), 1e5)
    run = LandingRun.from_trajectory(one, t, x, u, "touchdown", solve_times=[1e-3, 2e-3])
    assert run.dt == 0.1 and run.t_f == 0.15 and run.fuel_used == 15.0
    assert run.median_solve_time() == pytest.approx(1.5e-3)
    assert run.event == "touchdown" and run.kind == "vertical" and run.target == 0.0
    assert "touchdown after 0.15 s" in run.summary()
    with pytest.raises(ValueError, match="solve_times"):
        LandingRun.from_trajectory(one, t, x, u, "touchdown", solve_times=[1e-3])
    with pytest.raises(ValueError, match="lander"):
        LandingRun.from_trajectory(ke.CartPendulum(), t, x, u, "touchdown")
    with pytest.raises(ValueError, match="event"):
        Run(t=t, x=x, u=u, event="crashed")


def test_a_landing_run_plots_as_a_landing():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    one = ke.VerticalLander()
    run = one.simulate_until_touchdown([50.0, -5.0, 55_000.0], np.full((1, 1), 5e5), 0.5)
    fig = run.plot()
    assert len(fig.axes) >= 4
    plt.close(fig)
    with pytest.raises(ValueError, match="others"):
        run.plot(others={"again": run})
