"""The machinery behind the exercise checks (koopedu/checks/_core.py): reports, run_check
and the fallback that keeps a notebook running with an exercise left undone."""

from __future__ import annotations

import numpy as np
import pytest

from koopedu.checks import CheckReport, fallback, run_check


def reference(x, scale=2.0):
    return scale * np.asarray(x)


def stub(x, scale=2.0):
    raise NotImplementedError()


def test_fallback_keeps_a_working_function_and_replaces_a_stub(capsys):
    def mine(x, scale=2.0):
        return scale * np.asarray(x)

    assert fallback(mine, reference, np.ones(3)) is mine
    assert capsys.readouterr().out == ""
    assert fallback(stub, reference, np.ones(3), scale=3.0) is reference
    assert "stub is not done yet" in capsys.readouterr().out
    assert fallback(lambda x, scale=2.0: 1 / 0, reference, 1.0, name="broken") is reference
    assert "broken raised ZeroDivisionError" in capsys.readouterr().out


def test_fallback_rejects_a_misspelt_keyword_instead_of_blaming_the_learner():
    """A misspelt option (``nmae=`` for ``name=``) used to reach the learner's function,
    which raised TypeError, and the reference was used with a note blaming the learner."""
    def mine(x, scale=2.0):
        return scale * np.asarray(x)

    with pytest.raises(TypeError, match="nmae"):
        fallback(mine, reference, np.ones(3), nmae="my function")
    with pytest.raises(TypeError, match="scael"):
        fallback(stub, reference, np.ones(3), scael=3.0)


def test_fallback_needs_callables():
    with pytest.raises(ValueError, match="`reference`"):
        fallback(stub, None, 1.0)
    with pytest.raises(ValueError, match="`student`"):
        fallback(3.0, reference, 1.0)


def test_run_check_reports_cases_and_learner_errors(capsys):
    def body(case):
        case("first", True, "ok")
        case("second", False, "wrong", hint="look again", stop=True)
        case("never reached", True)

    report = run_check("ex", body)
    assert isinstance(report, CheckReport) and not report.passed
    assert [c.name for c in report.cases] == ["first", "second"]
    text = capsys.readouterr().out
    assert "[PASS] first: ok" in text and "hint: look again" in text
    assert "1 of 2 public checks failed" in text and "all tests passed" not in text

    def raises(case):
        case("runs", True)
        raise NotImplementedError()

    report = run_check("ex", raises, verbose=False)
    assert not report and report.cases[-1].message == "it raises NotImplementedError"
    assert run_check("ex", lambda case: case("a", True), verbose=False).passed
    assert not run_check("ex", lambda case: None, verbose=False).passed  # no case: not passed
