"""``koopedu doctor``: the learner's environment check."""

from __future__ import annotations

import io
import sys

import pytest

from koopedu.course import doctor as doc
from koopedu.course import main


def _run(checks):
    out = io.StringIO()
    return doc.doctor(checks, out=out), out.getvalue()


def test_everything_here_works_and_the_solvers_really_solve(capsys):
    assert main(["doctor"]) == 0
    text = capsys.readouterr().out
    for name in ("Python", "numpy", "scipy", "cvxpy solver OSQP", "cvxpy solver DAQP",
                 "cvxpy solver CLARABEL", "casadi IPOPT", "matplotlib backend",
                 "Jupyter kernel python3", "jupyterlab_widgets"):
        assert f"[ok  ] {name}" in text, text
    assert "x = 2.000000" in text            # IPOPT's minimiser of (x - 2)^2
    assert text.rstrip().endswith("everything the course needs is installed and works")


def test_a_missing_needed_package_fails_with_a_clear_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "scipy", None)      # import scipy -> ImportError
    status, text = _run([doc.check_python, doc._package("scipy")])
    assert status == 1
    assert "[FAIL] scipy" in text and "pip install scipy" in text
    assert text.strip().splitlines()[-1] == \
        "koopedu doctor: needed but missing or broken: scipy"


def test_a_missing_widgets_frontend_only_warns(monkeypatch):
    monkeypatch.setitem(sys.modules, "jupyterlab_widgets", None)
    check = doc._package("jupyterlab_widgets", "jupyterlab-widgets", needed=False,
                         extra="lab")
    status, text = _run([check])
    assert status == 0
    assert "[warn] jupyterlab_widgets" in text and "pip install -e '.[lab]'" in text


def test_a_solver_cvxpy_does_not_see_fails(monkeypatch):
    cp = pytest.importorskip("cvxpy")
    monkeypatch.setattr(cp, "installed_solvers", lambda: ["SCS"])
    status, text = _run([doc._qp_solver("DAQP")])
    assert status == 1
    assert "[FAIL] cvxpy solver DAQP" in text and "not installed" in text


def test_a_broken_solver_that_raises_is_reported(monkeypatch):
    cp = pytest.importorskip("cvxpy")

    def broken(self, *args, **kwargs):
        raise RuntimeError("solver crashed")

    monkeypatch.setattr(cp.Problem, "solve", broken)
    status, text = _run([doc._qp_solver("OSQP")])
    assert status == 1 and "solver crashed" in text
