"""The receding-horizon loop (Algorithm 1) and the thesis's open-loop (3.5) and
re-initialized (3.6) modes."""

import numpy as np
import pytest

import koopedu as ke
from koopedu.loop import reference_window
from koopedu.systems import ops

DT = 0.05


def cart(friction: float = 2.0, spring: float = 0.0) -> ke.ControlSystem:
    """A cart: x'' = -friction x' - spring x + u. With spring = 0 it has an integrator:
    every position is an equilibrium with u = 0."""
    return ke.ControlSystem(lambda x, u: ops.vstack([x[1], -friction * x[1] - spring * x[0] + u[0]]),
                            n_states=2, n_inputs=1)


def exact_model(system, seed=0):
    """EDMD with the identity lift on data of a linear plant recovers its RK4 map exactly
    (RK4 of a linear ODE is a linear map), so the model is the plant."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(2, 40))
    U = rng.normal(size=(1, 40))
    Y = system.step(X, U, DT)
    return ke.edmd(ke.Snapshots(X, Y, U, dt=DT), ke.IdentityLift(2))


def test_step_tracking_has_zero_steady_state_error_with_an_integrator():
    """With an integrator, (x = [r, 0], u = 0) is an equilibrium at which every term of the
    cost (3.5) vanishes, so the MPC's fixed point has y = r exactly even though R > 0."""
    plant = cart()
    model = exact_model(plant)
    np.testing.assert_allclose(model.A, plant.step(np.eye(2), np.zeros((1, 2)), DT), atol=1e-12)
    mpc = ke.KoopmanMPC(model, horizon=30, Q=10.0, R=0.1, u_min=-1, u_max=1, output=[0])
    ref = ke.signals.step_reference(300, DT, t_switch=1.0, before=0.0, after=0.5)
    run = ke.closed_loop(plant, mpc, np.zeros(2), ref, 300, DT, progress=False)
    assert abs(run.x[0, -1] - 0.5) < 1e-6
    assert abs(run.u[0, -1]) < 1e-6
    assert np.all(np.abs(run.u) <= 1.0)
    assert run.n_failed == 0 and set(run.status) == {"solved"}


def test_without_an_integrator_the_same_cost_leaves_an_offset():
    """The contrast that makes the previous test meaningful: with a spring, holding y = r
    needs u != 0, which R penalizes, so the loop settles short of the reference."""
    plant = cart(spring=1.0)
    mpc = ke.KoopmanMPC(exact_model(plant), horizon=30, Q=10.0, R=0.1, output=[0])
    run = ke.closed_loop(plant, mpc, np.zeros(2), [[0.5]], 300, DT, progress=False)
    offset = 0.5 - run.x[0, -1]
    assert abs(run.x[0, -1] - run.x[0, -2]) < 1e-9           # it has settled
    assert offset > 1e-4                                      # ... short of the reference


def test_open_loop_modes_equal_feedback_when_the_model_is_exact():
    """If the model is the plant, the controller's own prediction is the plant's state, so
    never re-initializing (3.5) or re-initializing every 10 steps (3.6) changes nothing."""
    plant = cart()
    mpc = ke.KoopmanMPC(exact_model(plant), horizon=20, Q=10.0, R=0.1, u_min=-1, u_max=1,
                        output=[0])
    ref = ke.signals.sine_reference(120, DT, amplitude=0.3, period=3.0)
    runs = [ke.closed_loop(plant, mpc, [0.1, 0.0], ref, 120, DT, reinit_every=r, progress=False)
            for r in (1, None, 10)]
    for run in runs[1:]:
        np.testing.assert_allclose(run.x, runs[0].x, atol=1e-9)
        np.testing.assert_allclose(run.y_model, run.y, atol=1e-9)
    assert runs[1].reinit_every is None and runs[2].reinit_every == 10


def test_open_loop_belief_drifts_on_a_wrong_model_and_reinit_resets_it():
    """With a wrong model (friction 2 vs the plant's 1) the open-loop controller's belief
    C z drifts from the plant; re-initialization every 20 steps pulls it back each time."""
    plant, wrong = cart(friction=1.0), cart(friction=2.0)
    mpc = ke.KoopmanMPC(exact_model(wrong), horizon=20, Q=10.0, R=0.1, output=[0])
    ref = np.full((1, 100), 0.4)
    open_loop = ke.closed_loop(plant, mpc, np.zeros(2), ref, 100, DT, reinit_every=None,
                               progress=False)
    reinit = ke.closed_loop(plant, mpc, np.zeros(2), ref, 100, DT, reinit_every=20,
                            progress=False)
    feedback = ke.closed_loop(plant, mpc, np.zeros(2), ref, 100, DT, progress=False)
    gap_open = np.max(np.abs(open_loop.y_model - open_loop.y))
    gap_reinit = np.max(np.abs(reinit.y_model - reinit.y))
    assert gap_open > 1e-2
    assert gap_reinit < gap_open
    for k in range(0, 100, 20):                               # belief = plant at each re-init
        assert reinit.y_model[0, k] == pytest.approx(reinit.y[0, k], abs=1e-12)
    np.testing.assert_allclose(feedback.y_model, feedback.y, atol=1e-12)
    assert feedback.rmse() < open_loop.rmse()


def test_reference_window_holds_the_last_column():
    ref = np.arange(5.0)[None, :]
    np.testing.assert_array_equal(reference_window(ref, 0, 2), [[0, 1, 2]])
    np.testing.assert_array_equal(reference_window(ref, 3, 3), [[3, 4, 4, 4]])
    np.testing.assert_array_equal(reference_window(ref[:, :1], 7, 2), [[0, 0, 0]])


def test_run_record_shapes_metrics_and_plot():
    plant = cart()
    mpc = ke.KoopmanMPC(exact_model(plant), horizon=10, Q=10.0, R=0.1, u_min=-1, u_max=1,
                        output=[0])
    ref = ke.signals.step_reference(40, DT, t_switch=0.5, before=0.0, after=0.2)
    run = ke.closed_loop(plant, mpc, np.zeros(2), ref, 25, DT, progress=False, label="K")
    assert run.x.shape == (2, 26) and run.u.shape == (1, 25) and run.t.shape == (26,)
    assert run.y_ref.shape == (1, 26) and run.y_pred.shape == (1, 25, 11)
    assert run.solve_time.shape == (25,) and len(run.status) == 25 and run.ok.all()
    np.testing.assert_allclose(run.y_ref, ref[:, :26])
    assert run.rmse() == pytest.approx(ke.rmse(run.x[:1], ref[:, :26]))
    assert run.rrmse() == pytest.approx(ke.rrmse(run.x[:1], ref[:, :26]))
    assert "K" in run.summary()
    # the plan made at step k starts at the state of step k
    np.testing.assert_allclose(run.y_pred[0, :, 0], run.x[0, :25], atol=1e-12)
    import matplotlib

    matplotlib.use("Agg")
    fig = run.plot(u_bounds=(-1, 1))
    assert len(fig.axes) == 2
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_failures_are_recorded_or_raised_per_the_controllers_choice():
    plant = cart()
    kw = dict(horizon=10, Q=1.0, R=1.0, u_min=-0.01, u_max=0.01, y_max=-5.0, output=[0],
              soft=False)
    with pytest.raises(ke.MPCFailure):
        ke.closed_loop(plant, ke.KoopmanMPC(exact_model(plant), **kw), np.zeros(2), [[0.0]],
                       5, DT, progress=False)
    run = ke.closed_loop(plant, ke.KoopmanMPC(exact_model(plant), on_failure="fallback", **kw),
                         np.zeros(2), [[0.0]], 5, DT, progress=False)
    assert run.n_failed == 5 and set(run.status) == {"infeasible"}
    np.testing.assert_allclose(run.u, 0.0)


def test_closed_loop_argument_checks():
    plant = cart()
    mpc = ke.KoopmanMPC(exact_model(plant), horizon=5, Q=1.0, R=1.0, output=[0])
    with pytest.raises(ValueError, match="y_ref"):
        ke.closed_loop(plant, mpc, np.zeros(2), np.zeros((2, 10)), 5, DT, progress=False)
    with pytest.raises(ValueError, match="x0"):
        ke.closed_loop(plant, mpc, np.zeros(3), np.zeros((1, 10)), 5, DT, progress=False)
    with pytest.raises(ValueError, match="n_steps"):
        ke.closed_loop(plant, mpc, np.zeros(2), np.zeros((1, 10)), 0, DT, progress=False)
    with pytest.raises(ValueError, match="reinit_every"):
        ke.closed_loop(plant, mpc, np.zeros(2), np.zeros((1, 10)), 5, DT, reinit_every=-1,
                       progress=False)
    with pytest.raises(ValueError, match="dt"):
        ke.closed_loop(plant, mpc, np.zeros(2), np.zeros((1, 10)), 5, 0.01, progress=False)
    with pytest.raises(ValueError, match="controller"):
        ke.closed_loop(plant, object(), np.zeros(2), np.zeros((1, 10)), 5, DT, progress=False)
