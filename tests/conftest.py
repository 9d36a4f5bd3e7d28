"""Fixtures shared by the landing tests: the two landers of Wang and Song (2018) and their
Koopman models fitted once per test module."""

import pytest

import koopedu as ke
from koopedu import landing as lk


@pytest.fixture(scope="module")
def vertical():
    return ke.VerticalLander()


@pytest.fixture(scope="module")
def planar():
    return ke.PlanarLander()


@pytest.fixture(scope="module")
def vertical_model(vertical):
    return lk.fit_landing_model(vertical, dt=0.5, seed=0)


@pytest.fixture(scope="module")
def planar_model(planar):
    return lk.fit_landing_model(planar, dt=0.5, seed=0)


@pytest.fixture(scope="session")
def masters_live():
    """Every master's own answers, ``{exercise id: function}``: the expected values of the
    hidden tests (run them inside ``live_answers(masters_live)``, as ``koopedu grade``
    does; the public checks alone read the values the release stored)."""
    from pathlib import Path

    from koopedu.course.checks._expected import master_answers

    out = {}
    for path in sorted((Path(__file__).resolve().parents[1] / "solutions").glob("[0-9]*.ipynb")):
        out.update(master_answers(path))
    return out
