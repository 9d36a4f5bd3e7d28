"""Output feedback the Korda-Mezic way: the delay state built online equals
``delay_snapshots``' columns, a wrong order or count is refused by name, the loop's
``measure`` and ``preview``, a model update equals a rebuild, the split timing, and the
warning of an ill-conditioned fit."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import koopedu as ke
from koopedu.mpc.output_feedback import START_UP


# --------------------------------------------------------------------------- delay state
@pytest.mark.parametrize("order", ke.delay.DELAY_ORDERS)
@pytest.mark.parametrize("delays", [0, 1, 3])
@pytest.mark.parametrize("p, m", [(1, 1), (2, 1), (1, 2), (2, 0)])
def test_delay_state_online_equals_delay_snapshots_columns(order, delays, p, m):
    rng = np.random.default_rng(delays + 10 * p + 100 * m)
    T = 12
    Ys, Us = rng.normal(size=(p, 3, T + 1)), rng.normal(size=(m, 3, T))
    data = ke.delay_snapshots(Ys, Us, delays=delays, order=order)
    assert data.delay == ke.DelayEmbedding(p, m, delays, order)
    X = data.X.reshape(data.n_states, 3, T - delays)
    for j in range(3):
        s = ke.DelayState(data.delay)
        s.start(Ys[:, j, 0])
        for k in range(1, T + 1):
            assert s.ready == (k - 1 >= delays)
            if s.ready:
                np.testing.assert_array_equal(s.state(), X[:, j, k - 1 - delays])
            s.push(Us[:, j, k - 1], Ys[:, j, k])
        np.testing.assert_array_equal(s.state(), data.Y.reshape(data.n_states, 3, -1)[:, j, -1])


def test_delays_counts_past_samples_and_n_delays_still_works():
    rng = np.random.default_rng(0)
    Ys, Us = rng.normal(size=(1, 2, 9)), rng.normal(size=(1, 2, 8))
    old, new = ke.delay_snapshots(Ys, Us, 2), ke.delay_snapshots(Ys, Us, delays=1)
    np.testing.assert_array_equal(old.X, new.X)
    np.testing.assert_array_equal(old.U, new.U)
    assert new.n_states == 3 and ke.DelayEmbedding(1, 1, 1).names == ("y[k]", "y[k-1]", "u[k-1]")
    assert ke.DelayEmbedding(1, 1, 1, "interleaved").names == ("y[k]", "u[k-1]", "y[k-1]")


def test_delay_arguments_are_refused_by_name():
    Ys, Us = np.zeros((1, 2, 9)), np.zeros((1, 2, 8))
    with pytest.raises(ValueError, match="`delays`.*`n_delays`.*not both"):
        ke.delay_snapshots(Ys, Us, 2, delays=1)
    with pytest.raises(ValueError, match="`delays`"):
        ke.delay_snapshots(Ys, Us)
    with pytest.raises(ValueError, match="`order`.*'outputs_first', 'interleaved'"):
        ke.delay_snapshots(Ys, Us, delays=1, order="paper")
    with pytest.raises(ValueError, match="`delays`"):
        ke.DelayEmbedding(1, 1, -1)
    with pytest.raises(ValueError, match="`delays` = 8"):
        ke.delay_snapshots(Ys, Us, delays=8)
    s = ke.DelayState(ke.DelayEmbedding(1, 1, 1))
    with pytest.raises(ValueError, match="start"):
        s.push([0.0], [0.0])
    s.start([0.0])
    with pytest.raises(ValueError, match="1 past step"):
        s.state()
    with pytest.raises(ValueError, match="`u`.*shape"):
        s.push([0.0, 1.0], [0.0])


def _delay_model(order="outputs_first", delays=1, seed=0):
    """A linear system seen through one output, fitted by DMD with control on delays."""
    rng = np.random.default_rng(seed)
    A = np.array([[0.9, 0.2], [-0.2, 0.9]])
    B = np.array([[0.0], [0.1]])
    X = np.empty((2, 20, 41))
    X[:, :, 0] = rng.normal(size=(2, 20))
    Us = rng.uniform(-1, 1, (1, 20, 40))
    for k in range(40):
        X[:, :, k + 1] = A @ X[:, :, k] + B @ Us[:, :, k]
    data = ke.delay_snapshots(X[:1], Us, delays=delays, order=order, dt=0.1)
    return ke.edmd(data, ke.IdentityLift(data.n_states)), data.delay, (A, B)


def _mpc(model, **kw):
    return ke.KoopmanMPC(model, horizon=15, Q=1.0, R=0.01, u_min=-1, u_max=1, output=[0], **kw)


def test_output_feedback_refuses_a_wrong_count_or_order_by_name():
    model, emb, _ = _delay_model()
    with pytest.raises(ValueError, match="`delays`"):
        ke.OutputFeedbackMPC(_mpc(model), ke.DelayEmbedding(1, 1, 2))
    with pytest.raises(ValueError, match="order='interleaved'.*the `order` differs"):
        ke.OutputFeedbackMPC(_mpc(model), ke.DelayEmbedding(1, 1, 1, "interleaved"))
    with pytest.raises(TypeError, match="`embedding`"):
        ke.OutputFeedbackMPC(_mpc(model), (1, 1, 1))
    with pytest.raises(ValueError, match="current outputs"):
        ke.OutputFeedbackMPC(ke.KoopmanMPC(model, horizon=5, Q=1.0, R=0.01, output=[1]), emb)
    ke.OutputFeedbackMPC(_mpc(model), emb)             # the fit's own layout is accepted


def _linear_plant(A, B):
    return ke.systems.DiscreteSystem(lambda x, u: ke.systems.ops.vstack(
        [A[0, 0] * x[0] + A[0, 1] * x[1] + B[0, 0] * u[0],
         A[1, 0] * x[0] + A[1, 1] * x[1] + B[1, 0] * u[0]]), 2, 1, dt=0.1)


def test_closed_loop_runs_an_output_feedback_controller_with_the_authors_start_up():
    model, emb, (A, B) = _delay_model()
    plant = _linear_plant(A, B)
    ofb = ke.OutputFeedbackMPC(_mpc(model), emb)
    run = ke.closed_loop(plant, ofb, [0.5, -0.3], [[0.4]], 80, 0.1, measure=[0],
                         progress=False)
    assert run.status[0] == START_UP and run.u[0, 0] == 0.0      # one zero-input step
    assert all(s == "solved" for s in run.status[1:]) and run.ok.all()
    assert run.output == [0] and abs(run.x[0, -1] - 0.4) < 0.05
    # the delay state of an observable 2nd-order system is exact: the plan's first output
    # (the controller's belief) is the plant's output at every solved step
    np.testing.assert_allclose(run.y_model[0, 1:-1], run.x[0, 1:-1], atol=1e-8)
    np.testing.assert_allclose(run.info["y"][0], run.x[0])
    assert np.isnan(run.y_model[0, 0]) and np.isfinite(run.y_model[0, 1:-1]).all()
    # a callable measurement gives the same run; the record keeps y and the reference
    same = ke.closed_loop(plant, ofb, [0.5, -0.3], [[0.4]], 80, 0.1,
                          measure=lambda x: x[:1], progress=False)
    np.testing.assert_allclose(same.x, run.x)
    assert same.output == [] and same.info["y_ref"].shape == (1, 81)


def test_closed_loop_output_feedback_arguments_are_refused_by_name():
    model, emb, (A, B) = _delay_model()
    plant = _linear_plant(A, B)
    ofb = ke.OutputFeedbackMPC(_mpc(model), emb)
    with pytest.raises(ValueError, match="pass `measure`"):            # y of size 1 needed
        ke.closed_loop(plant, ofb, [0.5, -0.3], [[0.4]], 5, 0.1, progress=False)
    with pytest.raises(ValueError, match="`measure`.*rows"):
        ke.closed_loop(plant, ofb, [0.5, -0.3], [[0.4]], 5, 0.1, measure=[2], progress=False)
    with pytest.raises(ValueError, match="`measure`"):
        ke.closed_loop(plant, ofb, [0.5, -0.3], [[0.4]], 5, 0.1, measure=[0, 1],
                       progress=False)
    with pytest.raises(ValueError, match="reinit_every"):
        ke.closed_loop(plant, ofb, [0.5, -0.3], [[0.4]], 5, 0.1, measure=[0],
                       reinit_every=None, progress=False)
    with pytest.raises(ValueError, match="`preview`"):
        ke.closed_loop(plant, ofb, [0.5, -0.3], [[0.4]], 5, 0.1, measure=[0],
                       preview="next", progress=False)
    # the delay-state controller without its wrapper: the message says what to do
    with pytest.raises(ValueError, match="OutputFeedbackMPC.*measure"):
        ke.closed_loop(plant, _mpc(model), [0.5, -0.3], [[0.4]], 5, 0.1, progress=False)


class _Recorder:
    """A controller that records the reference windows it is given."""

    def __init__(self):
        self.windows, self.last = [], None
        self.horizon, self.n_outputs, self.n_states, self.n_inputs, self.dt = 3, 1, 2, 1, 0.1

    def reset(self, x0=None):
        self.windows = []

    def control(self, x, y_ref):
        self.windows.append(np.array(y_ref))
        self.last = ke.MPCSolution(np.zeros((1, 3)), np.zeros((1, 4)), "solved", True, 0.0)
        return np.zeros(1)


@pytest.mark.parametrize("preview", ["window", "hold"])
def test_preview_window_or_next_sample_held(preview):
    plant = _linear_plant(np.eye(2), np.ones((2, 1)))
    rec = _Recorder()
    ref = np.arange(6.0)[None, :]
    ke.closed_loop(plant, rec, [0.0, 0.0], ref, 6, 0.1, preview=preview, progress=False)
    for k, w in enumerate(rec.windows):
        want = (np.minimum(np.arange(k, k + 4), 5) if preview == "window"
                else np.full(4, min(k + 1, 5)))
        np.testing.assert_array_equal(w[0], want)


# --------------------------------------------------------------------------- model update
def _random_model(rng, N=4, m=2):
    A = rng.normal(size=(N, N))
    A *= 0.95 / max(abs(np.linalg.eigvals(A)))
    return ke.KoopmanPredictor(A, rng.normal(size=(N, m)), np.eye(N), ke.IdentityLift(N),
                               dt=0.1)


@pytest.mark.parametrize("solver, path", [("daqp", "direct"), ("osqp", "direct"),
                                          (None, "cvxpy")])
@pytest.mark.parametrize("soft", [False, True])
def test_model_update_equals_a_rebuild(solver, path, soft):
    rng = np.random.default_rng(3)
    kw = dict(horizon=12, Q=np.diag([1.0, 2.0]), R=0.1 * np.eye(2), u_min=-1, u_max=1,
              output=[0, 1], constrained=[2], y_min=-0.3, y_max=0.3, soft=soft,
              path=path, solver=solver, on_failure="fallback")
    mpc = ke.KoopmanMPC(_random_model(rng), **kw)
    for _ in range(3):
        new = _random_model(rng)
        mpc.update_model(new.A, new.B)
        mpc.reset()
        rebuilt = ke.KoopmanMPC(new, **kw)
        np.testing.assert_array_equal(mpc.H, rebuilt.H)
        np.testing.assert_array_equal(mpc.G, rebuilt.G)
        np.testing.assert_array_equal(mpc.A, new.A)
        for _ in range(3):
            x, r = rng.normal(size=4), rng.normal(size=(2, 13)) * 0.3
            u1, u2 = mpc.control(x, r), rebuilt.control(x, r)
            assert mpc.last.status == rebuilt.last.status
            np.testing.assert_allclose(u1, u2, atol=1e-6)
            np.testing.assert_allclose(mpc.last.y_pred, rebuilt.last.y_pred, atol=1e-5)


def test_model_update_refuses_a_wrong_shape_by_name():
    mpc = ke.KoopmanMPC(_random_model(np.random.default_rng(0)), horizon=5, Q=1.0, R=0.1,
                        output=[0])
    with pytest.raises(ValueError, match="`A`.*shape"):
        mpc.update_model(np.eye(3), mpc.B)
    with pytest.raises(ValueError, match="`B`.*NaN"):
        mpc.update_model(mpc.A, np.full(mpc.B.shape, np.nan))


def test_relinearized_mpc_solves_the_qp_of_its_linearization():
    motor = ke.DCMotor()
    kw = dict(Q=1.0, R=0.01, u_min=-1, u_max=1, output=[1], constrained=[1], y_min=-0.4,
              y_max=0.4)
    lmpc = ke.mpc.RelinearizedMPC(motor, 0.01, 20, **kw)
    lmpc.reset()
    x = np.array([0.3, 0.1])
    u0 = lmpc.control(x, [0.2])                    # linearized at (x, 0)
    u1 = lmpc.control(x, [0.2])                    # linearized at (x, u0), model updated
    fresh = ke.KoopmanMPC(ke.local_linearization(motor, x, u0, 0.01), 20, soft=False, **kw)
    np.testing.assert_allclose(u1, fresh.control(x, [0.2]), atol=1e-8)
    assert lmpc.last.lift_time > 0 and lmpc.mpc.problem.soft is False   # the paper's bounds


# --------------------------------------------------------------------------- timing
def test_the_solve_record_splits_lift_and_qp_time():
    model, emb, (A, B) = _delay_model()
    mpc = _mpc(model)
    mpc.control(np.zeros(3), [0.2])
    sol = mpc.last
    assert sol.lift_time > 0 and 0 < sol.qp_time <= sol.solve_time
    mpc.control_from(np.zeros(3), [0.2])
    assert mpc.last.lift_time == 0.0
    run = ke.closed_loop(_linear_plant(A, B), ke.OutputFeedbackMPC(mpc, emb), [0.1, 0.0],
                         [[0.2]], 5, 0.1, measure=[0], progress=False)
    assert run.info["lift_times"].shape == run.info["qp_times"].shape == (5,)
    assert (run.info["lift_times"][1:] > 0).all()
    assert np.all(run.info["lift_times"] + run.info["qp_times"] <= run.solve_times + 1e-12)


# --------------------------------------------------------------------------- conditioning
def _near_dependent(eps):
    rng = np.random.default_rng(0)
    X = rng.normal(size=(1, 400))
    X2 = np.vstack([X, X + eps * rng.normal(size=(1, 400))])    # two nearly equal states
    U = rng.normal(size=(1, 400))
    return ke.Snapshots(X2, 0.5 * X2 + U, U), ke.IdentityLift(2)


def test_an_ill_conditioned_fit_warns_at_the_callers_line_and_says_what_to_do():
    data, lift = _near_dependent(1e-9)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = sys._getframe().f_lineno + 1
        model = ke.edmd(data, lift)
    (w,) = [w for w in caught if w.category is ke.ConditioningWarning]
    assert Path(w.filename).resolve() == Path(__file__).resolve() and w.lineno == line
    for advice in ("ridge", "fewer centres", "more varied data"):
        assert advice in str(w.message)
    assert model.info["cond_G_scaled"] > ke.regression.COND_LIMIT
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ke.edmd(data, lift, ridge=1e-6)                   # a ridge makes it well posed
        ke.edmd(*_near_dependent(1e-2))                   # distinct enough: no warning
        X = np.random.default_rng(1).normal(size=(2, 100))   # an input never excited
        ke.edmd(ke.Snapshots(X, 0.5 * X, np.zeros((1, 100))), ke.IdentityLift(2))


def test_gram_condition_is_independent_of_the_features_units():
    rng = np.random.default_rng(2)
    W = rng.normal(size=(3, 200))
    G = W @ W.T / 200
    D = np.diag([1e-4, 1.0, 1e5])
    assert np.isclose(ke.regression.gram_condition(D @ G @ D),
                      ke.regression.gram_condition(G), rtol=1e-8)
