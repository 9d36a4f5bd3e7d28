"""The course's figures (koopedu/plotting/): they draw the data they are given on the axes
they say, and a wrong argument is a ValueError that names it, raised before matplotlib
sees it."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from koopedu import plotting as kp  # noqa: E402


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def xy(line):
    return np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)


def test_plot_states_draws_each_row_against_k_dt():
    rng = np.random.default_rng(0)
    X, dt = rng.standard_normal((3, 11)), 0.1
    fig = kp.plot_states(X, dt, preds={"model": X + 0.01})
    assert len(fig.axes) == 3
    for i, ax in enumerate(fig.axes):
        t, y = xy(ax.lines[0])
        np.testing.assert_allclose(t, np.arange(11) * dt)
        np.testing.assert_array_equal(y, X[i])
        np.testing.assert_allclose(xy(ax.lines[1])[1], X[i] + 0.01)


def test_plot_convergence_reference_slope_passes_through_the_last_point():
    dts = np.array([0.1, 0.05, 0.025])
    errors = np.array([3e-4, 2e-5, 1.3e-6])
    fig = kp.plot_convergence(dts, errors, orders=(4, 2))
    ax = fig.axes[0]
    for line, p in zip(ax.lines[1:], (4, 2), strict=True):
        h, e = xy(line)
        np.testing.assert_allclose(np.diff(np.log(e)) / np.diff(np.log(h)), p)
        np.testing.assert_allclose(e[-1], errors[-1])


def test_plot_tracking_draws_the_reference_and_the_tracked_row():
    x = np.vstack([np.linspace(0, 1, 6), np.zeros(6)])
    u = np.ones((1, 5))
    y_ref = np.full(5, 0.5)
    fig = kp.plot_tracking({"run": (x, u)}, y_ref, 0.2, output=0)
    ref, out = fig.axes[0].lines[:2]
    np.testing.assert_allclose(xy(ref)[0], np.arange(5) * 0.2)
    np.testing.assert_array_equal(xy(ref)[1], y_ref)
    np.testing.assert_array_equal(xy(out)[1], x[0])


def test_plot_spectra_counts_the_eigenvalues_outside_the_unit_circle():
    ev = np.array([1.2, 0.5 + 0.5j, 0.5 - 0.5j, -0.9])
    fig = kp.plot_spectra({"A": ev})
    ax = fig.axes[0]
    inside, outside = ax.lines[1], ax.lines[2]
    assert len(xy(inside)[0]) == 3 and len(xy(outside)[0]) == 1
    assert "spectral radius 1.2" in ax.get_title()


X4 = np.zeros((4, 6))


@pytest.mark.parametrize(("call", "name"), [
    (lambda: kp.plot_eigenvalues(np.array([0.5, 0.9])), "eigs"),
    (lambda: kp.plot_eigenvalues({}), "eigs"),
    (lambda: kp.plot_spectra(np.array([0.5, 0.9])), "eigs"),
    (lambda: kp.plot_tracking((X4, np.zeros((1, 5))), np.zeros(5), 0.1), "runs"),
    (lambda: kp.plot_tracking({"a": (X4, np.zeros((1, 5)))}, np.zeros(5), 0.0), "dt"),
    (lambda: kp.plot_tracking({"a": (X4, np.zeros((1, 5)))}, np.zeros(5), 0.1, output=4),
     "output"),
    (lambda: kp.plot_error_vs_n([5, 10], [1.0, 2.0, 3.0]), "ours"),
    (lambda: kp.plot_error_vs_n([5, 10], [1.0, 2.0], [1.0]), "theirs"),
    (lambda: kp.plot_states(X4, 0.0), "dt"),
    (lambda: kp.plot_convergence([0.1, 0.0], [1e-3, 1e-4]), "dts"),
    (lambda: kp.plot_belief(np.arange(10), np.zeros(8), np.zeros(10)), "y_true"),
    (lambda: kp.plot_belief(np.arange(10), np.zeros(10), np.zeros(9)), "y_believed"),
    (lambda: kp.plot_receding_horizon(np.zeros(6), [np.zeros(3)], np.zeros(5), 0.1), "plans"),
    (lambda: kp.plot_solve_times([5, 10], [1e-3, 2e-3]), "times"),
    (lambda: kp.plot_free_run(np.arange(6), X4, [X4]), "predictions"),
    (lambda: kp.cart_pendulum_animation(X4, 0.0, html=False), "dt"),
    (lambda: kp.phase_portrait(lambda X: X, grid=1), "grid"),
])
def test_a_wrong_argument_is_a_value_error_naming_it(call, name):
    with pytest.raises(ValueError, match=f"`{name}`"):
        call()


def test_a_misspelt_option_is_a_type_error():
    with pytest.raises(TypeError, match="titel"):
        kp.plot_states(X4, 0.1, titel="oops")
