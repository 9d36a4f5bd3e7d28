"""Course tooling: release student notebooks from the masters, open the course, grade.

The instructor masters in ``solutions/NN_name.ipynb`` carry nbgrader's markers
(``course/releasing.md`` describes them for instructors). :func:`release_notebook` turns
one master into its student version, the way ``nbgrader generate_assignment`` would:

- in a code cell, ``### BEGIN SOLUTION`` ... ``### END SOLUTION`` (markers included)
  becomes ``# YOUR CODE HERE`` and ``raise NotImplementedError()`` at the indentation of
  the ``BEGIN`` line; if the first line(s) inside the region are ``### STUB: <code>``,
  the ``<code>`` lines replace the ``raise`` (koopedu's extension, for exercises whose
  value later cells need);
- in a markdown cell the region becomes ``YOUR ANSWER HERE``;
- a cell marked ``solution: true`` without markers is replaced as a whole (nbgrader's rule);
- ``### BEGIN HIDDEN TESTS`` ... ``### END HIDDEN TESTS`` is removed;
- outputs and execution counts are removed;
- check cells (nbgrader ``grade: true`` or ``locked: true``) become read-only
  (``deletable: false, editable: false``); solution cells become undeletable, as
  nbgrader's ``LockCells`` does. nbgrader metadata is kept, so the student version also
  works with nbgrader.

Rules (each broken rule is a :class:`ReleaseError` naming the notebook, cell and line):
markers are whole lines in their canonical form; regions are balanced and not nested;
solution markers only in cells with nbgrader ``solution: true``; hidden-test markers only
in cells with nbgrader ``grade: true``; every nbgrader cell has a unique ``grade_id`` and
every grade cell its ``points`` (as nbgrader requires); and no non-trivial line of solution or hidden-test
text may survive in the student notebook unless the master also has it outside any
region (see :func:`trivial_line`).

The modules: :mod:`~koopedu.course.markers` (the markers and :class:`ReleaseError`),
:mod:`~koopedu.course.releasing` (one notebook, a folder), :mod:`~koopedu.course.grading`
(hidden tests in a fresh kernel), :mod:`~koopedu.course.exercises` (the table of the
masters' exercises), :mod:`~koopedu.course.cli` (the command below). Every public name is
importable from ``koopedu.course``.

Command line (console script ``koopedu``, or ``python -m koopedu.course``)::

    koopedu release [--source solutions] [--dest notebooks] [--check]
    koopedu grade notebooks/03_pendulum_prediction.ipynb [--master solutions/03_...]
    koopedu lab
    koopedu book            # the course book, see :mod:`~koopedu.course.book`
    koopedu doctor          # the environment check, see :mod:`~koopedu.course.doctor`
    koopedu exercises [--folder solutions] [--format text|markdown]
"""

import importlib

#: Where each public name lives; imported on first use (PEP 562), so that a notebook's
#: ``from koopedu.course import checks`` loads neither nbformat nor the release tooling.
_LAZY = {
    **dict.fromkeys(("_find_notebooks", "main"), "cli"),
    **dict.fromkeys(("ExerciseRow", "exercise_table", "format_table", "proposed_points"),
                    "exercises"),
    **dict.fromkeys(("GradeReport", "grade"), "grading"),
    **dict.fromkeys(("BEGIN_HIDDEN", "BEGIN_SOLUTION", "CODE_STUB", "END_HIDDEN",
                     "END_SOLUTION", "MASTER_PATTERN", "STUB_PREFIX", "TEXT_STUB", "Problem",
                     "ReleaseError", "trivial_line"), "markers"),
    **dict.fromkeys(("ReleaseReport", "notebook_text", "release", "release_notebook"),
                    "releasing"),
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "BEGIN_SOLUTION",
    "END_SOLUTION",
    "BEGIN_HIDDEN",
    "END_HIDDEN",
    "STUB_PREFIX",
    "CODE_STUB",
    "TEXT_STUB",
    "MASTER_PATTERN",
    "Problem",
    "ReleaseError",
    "ReleaseReport",
    "GradeReport",
    "trivial_line",
    "release_notebook",
    "release",
    "notebook_text",
    "grade",
    "ExerciseRow",
    "exercise_table",
    "format_table",
    "proposed_points",
    "main",
]
