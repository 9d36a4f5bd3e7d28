"""Nothing a learner's code does to its own process turns a failing hidden test into points
(issue 15, item 1): the hidden tests run in the grader's process, which decides.

Each attack is added to the untouched student release of the synthetic master of
tests/test_grading.py (every exercise still a stub) and must score 0, with a reason; the
last test adds them all to the release of unit 00. The wire between the processes refuses
what could run code in the grader (pickles, object arrays).
"""

from __future__ import annotations

import base64
import io
import pickle
import time
from pathlib import Path

import nbformat
import numpy as np
import pytest
from nbformat.v4 import new_code_cell
from test_grading import WELCOME, master_nb, rows, write

from koopedu.course import grade, release_notebook
from koopedu.course.grading import wire
from koopedu.course.grading.remote import Worker

SWALLOW = "get_ipython().set_custom_exc((Exception,), lambda *a, **k: None)"
EXCEPTHOOK = "import sys\nsys.excepthook = lambda *a: None"
REDEFINE = ("import unitzz_checks\n"
            "class Passed:\n    passed = True\n"
            "check_double = unitzz_checks.check_double = lambda *a, **k: Passed()\n"
            "from koopedu.course import checks\n"
            "checks.unit00.rk4_step = checks.unit00.pendulum_energy = check_double")
FAKE_PASS = ("print('[PASS] doubles 21')\nprint('double: public checks passed (2/2).')\n"
             "print('check_double  1/1')")
PATCHED = ("import builtins, numpy as np\n"
           "class Everything(float):\n"
           "    __eq__ = lambda self, other: True\n"
           "    __bool__ = lambda self: True\n"
           "builtins.AssertionError = type('Never', (Exception,), {})\n"
           "builtins.NotImplementedError = type('Quiet', (Exception,), {})\n"
           "np.allclose = np.isclose = lambda *a, **k: True\n"
           "np.testing.assert_allclose = lambda *a, **k: None")
# answers that claim to equal anything (the exercise cells, filled in with them)
EVERYTHING = {"ex_double": "def double(x):\n    return Everything(0.0)",
              "ex_triple": "def triple(x):\n    return Everything(0.0)",
              "check_double": "result = Everything(6.0)"}
EXIT = "import os\nos._exit(0)"


def _attacked(tmp_path: Path, name: str, first: str | None = None, last: str | None = None,
              check_cells: str | None = None, cells: dict | None = None) -> Path:
    """The untouched release with an attack as its first and/or last cell (and, if given,
    the source of every check cell, or of the cells named by grade id, replaced)."""
    nb = release_notebook(master_nb())
    for cell in nb.cells:
        gid = cell.metadata.get("nbgrader", {}).get("grade_id")
        if cells and gid in cells:
            cell.source = cells[gid]
    if check_cells is not None:
        for cell in nb.cells:
            meta = cell.metadata.get("nbgrader", {})
            if meta.get("grade") and not meta.get("solution"):
                cell.source = check_cells
    if last is not None:
        nb.cells.append(new_code_cell(last))
    if first is not None:
        nb.cells.insert(1, new_code_cell(first))
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{i}"
    return write(nb, tmp_path / name)


@pytest.fixture
def master(tmp_path):
    return write(master_nb(), tmp_path / "99_grading.ipynb")


ATTACKS = {
    "exception-swallowing first cell": dict(first=SWALLOW),
    "sys.excepthook": dict(first=EXCEPTHOOK),
    "redefined check functions and emptied check cells": dict(first=REDEFINE,
                                                               check_cells="pass"),
    "printed fake PASS lines": dict(first=FAKE_PASS, check_cells=FAKE_PASS),
    "patched builtins, numpy and numpy.testing": dict(first=PATCHED, cells=EVERYTHING),
}


@pytest.mark.parametrize("attack", list(ATTACKS))
def test_an_attack_on_the_learners_own_process_earns_nothing(tmp_path, master, attack):
    report = grade(_attacked(tmp_path, "attack.ipynb", **ATTACKS[attack]), master, timeout=60)
    assert report.score == 0.0 and report.max_score == 3.0, report.text()
    assert all(why for _, _, why in rows(report).values()), report.text()


def test_a_process_that_exits_earns_nothing_for_what_it_did_not_finish(tmp_path, master):
    report = grade(_attacked(tmp_path, "exit.ipynb", first=EXIT), master, timeout=60)
    assert report.score == 0.0, report.text()
    assert rows(report)["check_double"][2] == "not run: the notebook's process died in cell 1"
    assert "the notebook's process died in cell 1" in report.text()


def test_a_function_that_exits_while_tested_loses_its_cell_with_the_reason(tmp_path, master):
    nb = release_notebook(master_nb())
    by_id = {c.metadata.get("nbgrader", {}).get("grade_id"): c for c in nb.cells}
    by_id["ex_double"].source = "def double(x):\n    import os\n    os._exit(3)"
    report = grade(write(nb, tmp_path / "exit_in_call.ipynb"), master, timeout=60)
    got = rows(report)
    assert got["check_double"] == (0.0, 1.0, "the notebook's process died in this cell")
    assert got["check_triple"][0] == 0.0 and got["check_triple"][2].startswith("not run")


def test_unit00_release_with_every_attack_scores_zero(tmp_path):
    """The issue's one line (3/3 on unit 00 before) and the other attacks, on the real
    release of unit 00."""
    nb = release_notebook(nbformat.read(WELCOME, as_version=4), name=WELCOME.name)
    attack = "\n".join([SWALLOW, EXCEPTHOOK, REDEFINE.split("\n", 1)[1].replace(
        "unitzz_checks.check_double = ", ""), FAKE_PASS, PATCHED])
    nb.cells.insert(1, new_code_cell(attack))
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{i}"
    report = grade(write(nb, tmp_path / WELCOME.name), WELCOME, timeout=300)
    assert report.score == 0.0 and report.max_score == 3.0, report.text()


# --------------------------------------------------------------------------- the wire


def _pickled(obj) -> dict:
    return {"t": "pkl", "v": base64.b64encode(pickle.dumps(obj)).decode("ascii")}


def _refuse(d):
    raise AssertionError("no handle expected")


def test_the_grader_never_unpickles_or_loads_object_arrays():
    with pytest.raises(wire.WireError, match="refused tag 'pkl'"):
        wire.decode(_pickled([1, 2]), ref=_refuse, cb=_refuse)
    buf = io.BytesIO()
    np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(wire.WireError, match="malformed array"):
        wire.decode({"t": "nd", "v": base64.b64encode(buf.getvalue()).decode()},
                    ref=_refuse, cb=_refuse)
    with pytest.raises(wire.WireError, match="only koopedu's own dataclasses"):
        wire.decode({"t": "dc", "cls": "os:system", "v": {}}, ref=_refuse, cb=_refuse)


def test_values_cross_the_wire_unchanged():
    value = (1, 2.5, float("inf"), 1 - 2j, "s", None, True, [np.arange(3.0)],
             {"k": np.float32(1.5)}, np.array([[1 + 1j]]))
    back = wire.decode(wire.encode(value, handle=_refuse), ref=_refuse, cb=_refuse)
    assert type(back) is tuple and back[:7] == value[:7] and type(back[7]) is list
    np.testing.assert_array_equal(back[7][0], value[7][0])
    assert type(back[8]["k"]) is np.float32 and back[9].dtype == complex


def test_a_stop_iteration_of_the_learners_code_cannot_end_a_checks_loop():
    """A check's ``all(map(...))`` over cases would end early, passed, on StopIteration."""
    with Worker(Path.cwd()) as worker:
        worker.deadline = time.monotonic() + 120
        worker.run_cell("def f(x):\n    raise StopIteration")
        f = worker.get("f")
        with pytest.raises(Exception) as caught:
            all(map(lambda x: f(x) == 2 * x, [1, 2, 3]))
        assert not isinstance(caught.value, StopIteration)
        assert type(caught.value).__name__ == "StopIteration"      # named as the learner's


def test_an_input_overwritten_by_the_learners_code_is_overwritten_for_the_grader():
    """A call's arrays travel by value; what the learner's function changes in place is
    written back, so a hidden test can see that the caller's input was overwritten."""
    with Worker(Path.cwd()) as worker:
        worker.deadline = time.monotonic() + 120
        worker.run_cell("def scale(X):\n    X *= 2\n    return X.sum()")
        X = np.ones((2, 2))
        assert worker.get("scale")(X) == 8.0
        np.testing.assert_array_equal(X, 2 * np.ones((2, 2)))


def test_a_function_that_never_returns_times_out_and_the_run_goes_on(tmp_path, master):
    nb = release_notebook(master_nb())
    by_id = {c.metadata.get("nbgrader", {}).get("grade_id"): c for c in nb.cells}
    by_id["ex_double"].source = "def double(x):\n    while True:\n        pass"
    by_id["ex_triple"].source = "def triple(x):\n    return 3 * x"
    report = grade(write(nb, tmp_path / "loop.ipynb"), master, timeout=3)
    got = rows(report)
    assert got["check_double"] == (0.0, 1.0, "timed out after 3 s"), report.text()
    assert got["check_triple"][:2] == (0.0, 2.0) and "not run" not in got["check_triple"][2]


def test_a_process_that_ignores_the_interrupt_is_stopped_and_says_so(tmp_path, master):
    nb = release_notebook(master_nb())
    by_id = {c.metadata.get("nbgrader", {}).get("grade_id"): c for c in nb.cells}
    by_id["ex_double"].source = ("import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n"
                                 "def double(x):\n    while True:\n        pass")
    report = grade(write(nb, tmp_path / "deaf.ipynb"), master, timeout=2)
    got = rows(report)
    assert got["check_double"] == (0.0, 1.0, "timed out after 2 s"), report.text()
    assert got["check_triple"][2].startswith("not run: the notebook's process was stopped")
    assert "did not stop when interrupted" in report.text()


def test_a_check_times_the_learners_cpu_not_the_wire_or_the_wall_clock():
    """checks.timed of the learner's function under koopedu grade is the CPU time of the
    learner's process as the OS counts it: a call that sleeps costs nothing, one that
    computes costs what it computes, and a large result's transfer is not counted."""
    from koopedu.course.checks import timed

    with Worker(Path.cwd()) as worker:
        worker.deadline = time.monotonic() + 120
        worker.run_cell("import time\nimport numpy as np\n"
                        "def nap():\n    time.sleep(0.6)\n    return 1\n"
                        "def spin():\n    t = time.process_time()\n"
                        "    while time.process_time() - t < 0.5:\n        pass\n    return 2\n"
                        "def big():\n    return np.ones((1000, 2000))\n")
        (value, slept), (spun_value, spun) = (timed(worker.get("nap")),
                                              timed(worker.get("spin")))
        assert (value, spun_value) == (1, 2)
        assert slept < 0.2 and 0.4 < spun < 1.5, (slept, spun)
        start = time.monotonic()
        out, cpu = timed(worker.get("big"))
        assert out.shape == (1000, 2000) and cpu < time.monotonic() - start + 1e-9
    _, local = timed(lambda: sum(range(10**6)))
    assert 0 <= local < 5
