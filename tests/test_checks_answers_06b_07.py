"""Units 06b and 07: the public checks compute no expected value with the exercise's answer
(issue 15, item 2).

Each public check runs on the master's own answer while a profiler records every Python
function called; none of the library routines that answer an exercise of the unit
(:data:`koopedu.course.guard.ANSWERS`: ``ke.estimation.kalman_gain``,
``ke.landing.vertical_socp``, ``LanderLift`` ...) may be among them. The expected values
come from the values the release stored (``expected/<unit>.json``) and from properties.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

from koopedu.course.checks._expected import master_answers
from koopedu.course.guard import ANSWERS, _answer_functions

ROOT = Path(__file__).resolve().parents[1]
MASTERS = {"unit06b": ROOT / "solutions" / "06b_koopman_mpc_wins.ipynb",
           "unit07": ROOT / "solutions" / "07_lander.ipynb"}
CASES = [(unit, exercise) for unit in MASTERS for exercise in sorted(ANSWERS)
         if exercise.startswith(unit + ".")]


def _answer_codes(unit: str) -> dict:
    """{code object: public name} of every answer routine of ``unit``'s exercises."""
    codes = {}
    for exercise, paths in ANSWERS.items():
        if exercise.startswith(unit + "."):
            for path in paths:
                for fn, shown in _answer_functions(path):
                    codes[fn.__code__] = shown
    return codes


@pytest.fixture(scope="module")
def answers():
    return {unit: master_answers(path) for unit, path in MASTERS.items()}


@pytest.mark.parametrize("unit, exercise", CASES, ids=[e for _, e in CASES])
def test_the_public_check_calls_no_answer_of_its_unit(unit, exercise, answers):
    codes = _answer_codes(unit)
    check = getattr(importlib.import_module(f"koopedu.course.checks.{unit}"),
                    exercise.partition(".")[2])
    called: set[str] = set()

    def profile(frame, event, arg):
        if event == "call" and frame.f_code in codes:
            called.add(codes[frame.f_code])

    sys.setprofile(profile)
    try:
        report = check(answers[unit][exercise], verbose=False)
    finally:
        sys.setprofile(None)
    assert report.passed, report.text()
    assert not called, (f"the public check of {exercise} computes with the unit's answers "
                        f"{sorted(called)}: use stored values (Answer) or properties")
