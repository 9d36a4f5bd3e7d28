"""Unit 04's checks hold no answer (issue 15 item 2): the expected values come from the
master's answers (``Answer``: stored by the release, or live under the grader), and the
fallback table is the library's routines or one-``return`` adaptors of them."""

from __future__ import annotations

import ast
import inspect
import textwrap
from pathlib import Path

import numpy as np
import pytest

from koopedu.course.checks import unit04
from koopedu.course.checks._expected import live_answers, master_answers
from koopedu.course.guard import unwrap
from koopedu.mpc import KoopmanMPC, condense

MASTER = Path(__file__).resolve().parents[1] / "solutions" / "04_dense_mpc.ipynb"


@pytest.fixture(scope="module")
def master():
    return master_answers(MASTER)


def _failed(report) -> set[str]:
    return {c.name for c in report.cases if not c.passed}


def test_the_expected_matrices_are_the_masters_values_not_the_librarys(master):
    """With a 'master' whose answer differs from the library's, the library's answer fails
    the value cases: the checks compare with what Answer hands them, not with
    koopedu.mpc.condense."""
    def twice_abar(A, B, horizon):
        Abar, Bbar = condense.prediction_matrices(A, B, horizon)
        return 2.0 * Abar, Bbar

    def twice_h(*args):
        H, G, D = condense.condensed_cost(*args)
        return 2.0 * H, G, D

    fake = dict(master, **{"unit04.prediction_matrices": twice_abar,
                           "unit04.condensed_cost": twice_h})
    with live_answers(fake):
        pm = unit04.prediction_matrices(master["unit04.prediction_matrices"], verbose=False)
        cc = unit04.condensed_cost(master["unit04.condensed_cost"], verbose=False)
    assert "Abar = [I; A; A^2; ...; A^Np]" in _failed(pm)
    assert "H = Rbar + By^T Qbar By (2.43)" in _failed(cc)
    with live_answers(master):                     # and the true master passes
        assert unit04.prediction_matrices(master["unit04.prediction_matrices"],
                                          verbose=False).passed
        assert unit04.condensed_cost(master["unit04.condensed_cost"], verbose=False).passed


def test_the_expected_plans_are_the_masters_not_koopman_or_sparse_mpc(master):
    """The controller's plans are compared with the master's class (here a 'master' with a
    ten times larger R), not with KoopmanMPC or SparseMPC."""
    def heavier_r(model, horizon=100, *, solver_options=None, **problem):
        problem = dict(problem, R=10.0 * np.asarray(problem.get("R", 1.0), float))
        return KoopmanMPC(model, horizon, path="cvxpy", solver="CLARABEL",
                          solver_options=solver_options, **problem)

    with live_answers(dict(master, **{"unit04.dense_mpc": heavier_r})):
        report = unit04.dense_mpc(master["unit04.dense_mpc"], verbose=False)
    assert "plan equals the master's dense QP (active bounds)" in _failed(report)


def test_the_fallbacks_are_the_library_or_one_return_adaptors():
    """No reference_* implementation is left in the module, and each fallback is a library
    routine or a function whose body (after its docstring) is one return statement."""
    assert not [n for n in vars(unit04) if n.startswith("reference_") and n != "reference_for"]
    for name in ("prediction_matrices", "condensed_cost", "constraint_matrices", "dense_mpc"):
        fn = unwrap(unit04.reference(name))           # the function behind the guard
        if fn.__module__.startswith("koopedu.mpc"):
            continue
        assert fn.__module__ == unit04.__name__, (name, fn.__module__)
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn)))
        body = tree.body[0].body
        if isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]
        assert len(body) == 1 and isinstance(body[0], ast.Return), (
            f"the fallback of {name} is not one return statement")
        assert "library's" in (fn.__doc__ or ""), name


def test_the_constraint_rows_adaptor_gives_the_masters_rows(master):
    """The library's rows with the exercise's slack columns are the master's rows, also
    with infinite bounds (+inf in c) and two inputs."""
    rng = np.random.default_rng(4)
    A, B = unit04._random_predictor(rng, 4, 2)
    Abar, Bbar = condense.prediction_matrices(A, B, 3)
    Cc = rng.normal(size=(2, 4))
    bounds = (np.array([-1.0, -np.inf]), np.array([np.inf, 2.0]),
              np.array([-np.inf, -0.5]), np.array([0.7, np.inf]))
    mine = unit04.reference("constraint_matrices")(Abar, Bbar, Cc, 3, *bounds)
    want = master["unit04.constraint_matrices"](Abar, Bbar, Cc, 3, *bounds)
    for a, b in zip(mine, want, strict=True):
        np.testing.assert_array_equal(np.asarray(a).shape, np.asarray(b).shape)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
