"""The guard that keeps a library reference away from the learner's code while its
exercise is checked (koopedu._grading)."""

import pytest

from koopedu._grading import ReferenceBlocked, blocked, reference_for, references, unwrap


@reference_for("unitXX.double")
def double(x):
    return 2 * x


@reference_for("unitXX.box")
class Box:
    def __init__(self, v):
        self.v = v


def test_outside_a_block_nothing_changes():
    assert double(3) == 6
    assert Box(2).v == 2


def test_learner_code_inside_the_block_is_refused_with_a_clear_message():
    def wrapper(x):                 # "a submission that only wraps the reference"
        return double(x)

    with blocked("unitXX.double"):
        with pytest.raises(ReferenceBlocked, match="exercise unitXX.double"):
            wrapper(1)
    assert wrapper(1) == 2          # and it works again after the block


def test_a_class_reference_is_guarded_at_construction():
    with blocked("unitXX.box"), pytest.raises(ReferenceBlocked, match="Box"):
        Box(1)


def test_other_exercises_references_stay_available():
    with blocked("unitXX.other"):
        assert double(2) == 4


def test_library_code_may_still_call_the_reference():
    import koopedu._grading as g

    # a function whose module is koopedu's own (as the check comparing with the reference)
    namespace = {"__name__": "koopedu.checks.fake", "double": double}
    exec("def call(x):\n    return double(x)\n", namespace)
    with blocked("unitXX.double"):
        assert namespace["call"](5) == 10
    assert g._ACTIVE == {}


def test_blocks_nest_and_unwind_on_errors():
    import koopedu._grading as g

    with pytest.raises(KeyError):
        with blocked("unitXX.double"), blocked("unitXX.double"):
            raise KeyError("boom")
    assert g._ACTIVE == {}


def test_registry_and_unwrap():
    assert any(n.endswith("test_grading_guard.double") for n in references("unitXX.double")["unitXX.double"])
    assert unwrap(double)(4) == 8 and unwrap(len) is len
    with pytest.raises(ValueError, match="exercise"):
        reference_for("no_dot")
    with pytest.raises(ValueError, match="at least one"):
        reference_for()
