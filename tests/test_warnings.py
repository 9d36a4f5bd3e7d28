"""Every warning of the core points at the caller's line.

A warning attributed to a line inside koopedu (a fixed ``stacklevel`` that is one frame
short, or one too many) is useless to the reader, and under Python's default filter,
which reports a warning once per location, two calls on two different lines of the
caller's code then print one warning. Each warning the core raises is triggered here
twice, on two lines of this file, under the default filter: two warnings must arrive,
each attributed to this file and to its own line. :func:`test_core_warns_only_through_warn`
keeps new warnings on the same path (``koopedu._arguments.warn``).
"""

from __future__ import annotations

import ast
import operator
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import koopedu as ke
from koopedu.lifting import StackedLift, TrigLift
from koopedu.signals import random_uniform
from koopedu.systems import SlowManifold

PACKAGE = Path(ke.__file__).resolve().parent
# The course tooling, not the library (its warnings are covered by its own tests).
OTHER_AREAS = ("course",)


def _unstable():
    X = np.random.default_rng(0).normal(size=(2, 100))
    return ke.Snapshots(X, 1.5 * X, np.zeros((1, 100))), ke.IdentityLift(2)


def _too_few():
    X = np.random.default_rng(1).normal(size=(2, 8))
    return ke.Snapshots(X, 0.5 * X, np.ones((1, 8))), ke.RBFLift(X, "gauss")


# name -> (category, function, args, kwargs): the call that warns, made by the test itself
CASES = {
    "SpectralWarning (edmd)": (ke.SpectralWarning, ke.edmd, _unstable(), {}),
    "edmd with fewer samples than unknowns": (UserWarning, ke.edmd, _too_few(), {"ridge": 1e-6}),
    "RBFLift.from_data on transposed data": (
        UserWarning, ke.RBFLift.from_data, (np.random.default_rng(0).normal(size=(50, 3)), 2),
        {"seed": 0}),
    "StackedLift with duplicate features": (
        UserWarning, StackedLift, ([TrigLift(2, [0]), TrigLift(2, [0])],), {}),
    "lift + lift with duplicate features": (
        UserWarning, operator.add, (TrigLift(2, [0]), TrigLift(2, [0])), {}),
    "SlowManifold(continuous=True)": (
        DeprecationWarning, SlowManifold, (0.9, 0.5), {"continuous": True}),
    "hankel on transposed data": (
        UserWarning, ke.hankel, (np.arange(12.0).reshape(6, 2), 2), {}),
    "random_uniform(low=, high=)": (
        DeprecationWarning, random_uniform, (2, 3), {"low": -1.0, "high": 1.0}),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_warning_points_at_the_callers_line_once_per_line(name):
    category, fun, args, kwargs = CASES[name]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        first = sys._getframe().f_lineno + 1
        fun(*args, **kwargs)
        fun(*args, **kwargs)
    mine = [w for w in caught if issubclass(w.category, category)]
    assert len(mine) == 2, (f"{name}: two calls on two lines gave {len(mine)} warning(s) "
                            f"under the default filter")
    for w, line in zip(mine, (first, first + 1), strict=True):
        assert Path(w.filename).resolve() == Path(__file__).resolve(), (
            f"{name}: the warning points at {w.filename}:{w.lineno}, not at the caller")
        assert w.lineno == line


def _core_files():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] in OTHER_AREAS or rel.name == "_arguments.py":
            continue
        yield path


def test_core_warns_only_through_warn():
    """Before: SlowManifold and random_uniform called ``warnings.warn`` with a fixed
    ``stacklevel=2``, right only when the user calls them directly (not through koopedu)."""
    direct = []
    for path in _core_files():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and node.func.attr == "warn" and isinstance(node.func.value, ast.Name)
                    and node.func.value.id == "warnings"):
                direct.append(f"{path.relative_to(PACKAGE)}:{node.lineno}")
    assert not direct, ("warnings.warn with a fixed stacklevel (use koopedu._arguments.warn, "
                        f"which points at the first frame outside koopedu): {direct}")


def test_warn_called_from_deep_inside_koopedu_points_outside():
    """The helper itself: however many koopedu frames lie between, the caller's line."""
    from koopedu.course.experiments import pendulum_model

    X4 = np.random.default_rng(1).normal(size=(4, 100))
    data4 = ke.Snapshots(X4, 1.5 * X4, np.zeros((1, 100)))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = sys._getframe().f_lineno + 1
        pendulum_model(data=data4, lift=ke.IdentityLift(4), ridge=0.0)
    (w,) = [w for w in caught if w.category is ke.SpectralWarning]
    assert Path(w.filename).resolve() == Path(__file__).resolve() and w.lineno == line


def test_hankel_warning_through_koopedu_points_outside():
    """Before: ``stacklevel=2`` in hankel pointed at the koopedu function that called it
    (a course-side wrapper of it), not at the caller's line; here it is reached through
    unit 01b's fallback table."""
    from koopedu.course.checks.unit01b import reference

    reference_hankel = reference("hankel")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = sys._getframe().f_lineno + 1
        reference_hankel(np.arange(12.0).reshape(6, 2), 2)
    (w,) = [w for w in caught if "fewer samples" in str(w.message)]
    assert Path(w.filename).resolve() == Path(__file__).resolve() and w.lineno == line
