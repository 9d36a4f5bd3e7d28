"""Unit 01's eigenfunctions check does not rely on the order np.linalg.eig returns.

Before: the check caught the "not sorted" wrong answer only because np.linalg.eig happened
to return its test matrices' eigenvalues unsorted; at numpy 1.24/1.25 it returned them
sorted and the wrong answer passed (the reason for the numpy>=1.26 floor). Here an
eigensolver that sorts every non-diagonal matrix by decreasing modulus (the worst case
for the check: an unsorted answer is right on those) and returns a diagonal matrix's
eigenvalues in diagonal order (as LAPACK does) stands in for np.linalg.eig.
"""

from __future__ import annotations

import numpy as np
import pytest
from wrong_answers.unit01 import WRONG

from koopedu.course.checks import unit01

_EIG = np.linalg.eig


def _sorting_eig(M):
    ev, V = _EIG(M)
    M = np.asarray(M)
    if np.array_equal(M, np.diag(np.diag(M))):         # diagonal: diagonal order
        order = np.arange(len(ev))
    else:                                               # sorted by decreasing modulus
        order = np.argsort(-np.abs(ev), kind="stable")
    return ev[order], V[:, order]


class _Linalg:
    """np.linalg with the sorting eigensolver (for the wrong answer's namespace only)."""

    def __getattr__(self, name):
        return _sorting_eig if name == "eig" else getattr(np.linalg, name)


class _Numpy:
    linalg = _Linalg()

    def __getattr__(self, name):
        return getattr(np, name)


def _unsorted_answer():
    namespace = {"np": _Numpy()}
    exec(WRONG["unit01.eigenfunctions"]["not sorted"], namespace)
    return namespace["eigenfunctions"]


def test_the_stand_in_sorts_the_other_cases():
    """The stand-in makes the unsorted answer right on every non-diagonal matrix."""
    fn = _unsorted_answer()
    A = np.array([[0.9, 0.1, 0.0], [0.0, 0.3, 0.2], [0.0, 0.0, -0.6]])
    ev, _ = fn(A, np.asarray, np.eye(3))
    assert np.allclose(ev, [0.9, -0.6, 0.3])


@pytest.mark.parametrize("seed", [0, 23])
def test_an_unsorted_answer_fails_whatever_order_eig_returns(seed, masters_live):
    from koopedu.course.checks._expected import live_answers

    with live_answers(masters_live):
        report = unit01.eigenfunctions(_unsorted_answer(), verbose=False, seed=seed)
    assert not report.passed, report.text()
    failed = {c.name for c in report.cases if not c.passed}
    assert "sorted whatever order the eigensolver returns" in failed, report.text()
