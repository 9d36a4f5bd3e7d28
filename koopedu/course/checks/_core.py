"""The machinery behind the exercise checks: a report of named cases, each passed or
failed with a message and a hint, and the fallback that keeps a notebook running when an
exercise is left undone.

A check never raises on a wrong answer (a learner's notebook must keep running); it
prints one line per case and returns a :class:`CheckReport` whose ``passed`` is False.
It says "public checks passed", never "all tests passed": the instructor's hidden
tests may still find something.
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
import time
import traceback
from collections.abc import Callable
from contextlib import nullcontext
from dataclasses import dataclass, field

from koopedu.course.guard import ReferenceBlocked, blocked, live, unwrap

from ._expected import NoStoredValue

__all__ = ["Case", "CheckReport", "run_check", "fallback", "not_done", "expect", "strict", "timed",
           "exercise_namespace", "from_notebook", "answers"]

PASS, FAIL = "PASS", "FAIL"


@dataclass
class Case:
    """One checked property: its name, whether it held, what was found, and a hint."""

    name: str
    passed: bool
    message: str = ""
    hint: str = ""


@dataclass
class CheckReport:
    """The result of one exercise check.

    Attributes
    ----------
    exercise : str
        The exercise's name.
    cases : list of Case
    """

    exercise: str
    cases: list[Case] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        """True if every case passed (and there was at least one)."""
        return bool(self.cases) and all(c.passed for c in self.cases)

    def __bool__(self) -> bool:
        return self.passed

    def text(self) -> str:
        lines = [f"Checking {self.exercise}:"]
        for c in self.cases:
            tag = PASS if c.passed else FAIL
            line = f"  [{tag}] {c.name}"
            if c.message:
                line += f": {c.message}"
            lines.append(line)
            if not c.passed and c.hint:
                lines.append(f"         hint: {c.hint}")
        n_ok = sum(c.passed for c in self.cases)
        if self.passed:
            lines.append(f"{self.exercise}: public checks passed ({n_ok}/{len(self.cases)}).")
        else:
            lines.append(f"{self.exercise}: {len(self.cases) - n_ok} of {len(self.cases)} "
                         "public checks failed.")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self.text()

    def _repr_pretty_(self, p, cycle):  # IPython display
        p.text(self.text())


class _Stop(Exception):
    """Raised inside a check to end it after a failed case that later cases depend on."""


def timed(fn: Callable, *args) -> tuple[object, float]:
    """``(fn(*args), CPU seconds it took)``.

    The CPU time of the process that runs ``fn``: this one (``time.process_time``), or,
    for the learner's function under ``koopedu grade``, the learner's process as the
    operating system counts it. Neither the transfer of the arguments and the result
    between the two processes nor a busy machine's other work counts, so a check's
    "vectorized: under 2 s" means the same on a laptop, on CI and under the grader.
    """
    remote = sys.modules.get("koopedu.course.grading.remote")
    if remote is not None and type(fn) is remote.Remote:
        clock = fn._worker.cpu_seconds
    else:
        clock = time.process_time
    start = clock()
    value = fn(*args)
    return value, clock() - start


def not_done(exc: BaseException) -> bool:
    """True if ``exc`` is the stub's ``NotImplementedError``: the exercise is not done yet."""
    return isinstance(exc, NotImplementedError)


def run_check(exercise: str, body: Callable[[Callable[..., None]], None], *,
              verbose: bool = True, blocks: str | None = None) -> CheckReport:
    """Run a check body and collect its cases into a report (printed if ``verbose``).

    ``body(case)`` calls ``case(name, passed, message="", hint="", stop=False)`` once per
    property. An exception escaping the body becomes a failed case: a
    ``NotImplementedError`` says the exercise is not done yet; a
    :class:`~koopedu.course.guard.ReferenceBlocked` says the learner's code called the
    library's own answer; any other error shows its type and message.

    Parameters
    ----------
    exercise : str
        The exercise's name, as the report prints it.
    body : callable
        ``body(case)``, the checked properties.
    verbose : bool
        Print the report.
    blocks : str, optional
        The exercise id ``"unitNN.name"`` whose library references
        (:func:`koopedu.course.guard.reference_for`) are refused to the learner's code while
        the body runs, so that a submission that only wraps them fails.
    """
    report = CheckReport(exercise)

    def case(name, passed, message="", hint="", stop=False):
        report.cases.append(Case(name, bool(passed), message, hint))
        if stop and not passed:
            raise _Stop

    guard = blocked(blocks) if blocks is not None else nullcontext()
    try:
        with guard:
            body(case)
    except _Stop:
        pass
    except NoStoredValue as exc:
        report.cases.append(Case("expected values", False, str(exc),
                                 "call the check with its default arguments"))
    except ReferenceBlocked as exc:
        report.cases.append(Case("your function is your own", False, str(exc),
                                 "write the computation with numpy (and the helpers the "
                                 "exercise names) instead of calling koopedu's version"))
    except Exception as exc:  # noqa: BLE001 - every learner error becomes a failed case
        if not_done(exc):
            report.cases.append(Case("your function runs", False, "it raises NotImplementedError",
                                     "replace `raise NotImplementedError()` with your solution"))
        else:
            where = traceback.extract_tb(exc.__traceback__)[-1]
            report.cases.append(Case("your function runs", False,
                                     f"{type(exc).__name__}: {exc} (line {where.lineno})",
                                     "read the error message; check the shapes of your arrays"))
    if verbose:
        print(report.text())
    return report


def fallback(student: Callable, reference: Callable, *probe_args, name: str | None = None,
             verbose: bool = True, **probe_kwargs) -> Callable:
    """Return the learner's function if it runs on a probe input, else the reference.

    Later cells call this so that a notebook keeps running with an exercise left undone::

        rbf = checks.fallback(my_rbf, ke.RBF_TABLE["gauss"], np.ones(3), 1.0)

    The note it prints says whose implementation is in use. A function that raises
    ``NotImplementedError`` (the stub) or any other error on the
    probe is replaced by ``reference``, and a line says so. In the learner's process of
    ``koopedu grade`` the reference handed back is guarded in place
    (:func:`koopedu.course.guard.seal`): keeping it for a later exercise's function earns
    nothing while the exercise it answers is graded.

    Parameters
    ----------
    student : callable
        The learner's function.
    reference : callable or str
        koopedu's function with the same signature, or an exercise id
        ``"<unit>.<exercise>"`` (``"unit00.rk4_step"``) for the unit's own implementation,
        so that a student notebook names the exercise, not a reference solution.
    *probe_args, **probe_kwargs
        The probe input, passed to ``student``.
    name : str, optional
        What the note calls the learner's function (default: its ``__name__``).
    verbose : bool
        Print which implementation the cells below use (yours or koopedu's).

    Raises
    ------
    ValueError
        If ``student`` or ``reference`` is not callable.
    TypeError
        If a keyword in ``probe_kwargs`` is not a parameter of ``reference`` (a misspelt
        option, such as ``nmae=`` for ``name=``, is the caller's error, not the learner's).
    """
    if isinstance(reference, str):
        reference = _exercise_answer(reference)
    for arg, fn in (("student", student), ("reference", reference)):
        if not callable(fn):
            raise ValueError(f"`{arg}` must be a function, got {type(fn).__name__}")
    _check_keywords(reference, probe_kwargs)
    label = name or getattr(student, "__name__", "your function")
    try:
        student(*probe_args, **probe_kwargs)
    except Exception as exc:  # noqa: BLE001
        why = "is not done yet" if not_done(exc) else f"raised {type(exc).__name__}: {exc}"
        if verbose:
            print(f"note: {label} {why}; the cells below use koopedu's reference "
                  "implementation.")
        return unwrap(reference)
    if verbose:
        print(f"note: the cells below use your {label}.")
    return student


def _exercise_answer(exercise: str) -> Callable:
    """koopedu's implementation of ``"<unit>.<exercise>"`` from that unit's checks module;
    a ValueError names ``reference`` for an id that is not one."""
    unit, _, name = exercise.partition(".")
    try:
        module = importlib.import_module(f"koopedu.course.checks.{unit}")
        table = module.reference
    except (ImportError, AttributeError):
        raise ValueError(f"`reference` must be a function or an exercise id "
                         f"'<unit>.<exercise>' such as 'unit00.rk4_step', got {exercise!r}") from None
    return table(name)


def _check_keywords(reference: Callable, probe_kwargs: dict) -> None:
    """Raise ``TypeError`` for a probe keyword that ``reference`` does not take."""
    try:
        params = inspect.signature(reference).parameters.values()
    except (TypeError, ValueError):      # a builtin without a signature: nothing to check
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
        return
    known = {p.name for p in params if p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD,
                                                  inspect.Parameter.KEYWORD_ONLY)}
    unknown = sorted(set(probe_kwargs) - known)
    if unknown:
        raise TypeError(f"fallback() got unknown keyword(s) {', '.join(map(repr, unknown))}: "
                        f"not `name` and not a parameter of the reference "
                        f"({', '.join(sorted(known)) or 'none'})")


def strict() -> bool:
    """True when reproduced numbers must stay in their bands (``KOOPEDU_STRICT=1``, which
    the test suite sets so that CI fails on drift); False for a learner exploring."""
    return os.environ.get("KOOPEDU_STRICT", "") not in ("", "0")


def expect(value, low: float, high: float, *, what: str, why: str = "") -> bool:
    """Say whether a reproduced number is in its band, without stopping a learner.

    A notebook cell that reproduces a number (a table entry, a fuel gap) calls this instead
    of ``assert``: in the band it returns True quietly; outside it prints a note naming the
    number, its value, the band and what may have moved it (``why``), and returns False. Under
    the test suite (``KOOPEDU_STRICT=1``) it raises ``AssertionError`` instead, so CI still
    fails when a number drifts.

    Parameters
    ----------
    value : float
        The number the cell computed.
    low, high : float
        The band it is expected in (inclusive); ``-inf``/``inf`` for a one-sided band.
    what : str
        What the number is ("Koopman rRMSE over 3 s, %").
    why : str
        What usually moves it (a changed seed, a smaller data set, ...).

    Examples
    --------
    >>> expect(24.9, 15, 30, what="free-run error [%]")
    True
    """
    v = float(value)
    if not (low <= high):
        raise ValueError(f"`low` = {low} must not exceed `high` = {high}")
    if low <= v <= high:
        return True
    message = f"{what} = {v:.4g} is outside its band [{low:g}, {high:g}]"
    if strict():
        raise AssertionError(message)
    print(f"note: {message}." + (f" {why}" if why else "")
          + " (Expected if you changed a seed, a size or a setting above.)")
    return False


def exercise_namespace(path) -> dict:
    """Run a notebook's imports cell and all its exercise cells, as saved, in a fresh
    namespace, and return the namespace (the learner's functions and classes by name).

    The imports cell is the code cell tagged ``imports`` (else the first code cell); the
    exercise cells are the code cells with metadata ``koopedu.function``, which the course
    keeps self-contained given the imports. A cell that raises is skipped (its names are
    then missing), so an unfinished notebook still yields what is done.

    Parameters
    ----------
    path : str or Path
        The notebook, e.g. ``"04_dense_mpc.ipynb"`` beside the one that is running.

    Raises
    ------
    ValueError
        If ``path`` does not exist or is not a notebook.
    """
    from pathlib import Path

    import nbformat

    p = Path(path)
    if not p.is_file() or p.suffix != ".ipynb":
        raise ValueError(f"`path` must be a notebook file, got {str(path)!r} (not found)")
    nb = nbformat.read(p, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    tagged = [c for c in code if "imports" in c.metadata.get("tags", [])]
    cells = ([tagged[0] if tagged else code[0]] if code else []) + [
        c for c in code if "function" in c.metadata.get("koopedu", {})]
    namespace: dict = {"__name__": "__koopedu_exercise__"}
    for cell in cells:
        try:
            exec(compile(cell.source, f"<{p.name}>", "exec"), namespace)
        except Exception:  # noqa: BLE001 - an unfinished cell: its names stay missing
            continue
    return namespace


def from_notebook(path, function: str, reference: Callable | str, *probe_args,
                  verbose: bool = True, **probe_kwargs) -> Callable:
    """The learner's ``function`` from another unit's notebook, else koopedu's ``reference``.

    A later unit uses what the learner built in an earlier one (unit 05 runs the controller
    written in unit 04): the earlier notebook's exercise cells are run as saved
    (:func:`exercise_namespace`), and :func:`fallback` decides on a probe call, printing
    whose implementation the cells below use.

    Parameters
    ----------
    path : str or Path
        The earlier unit's notebook (save it after doing its exercises).
    function : str
        The name its exercise cell defines.
    reference : callable or str
        koopedu's implementation with the same signature, or an exercise id as for
        :func:`fallback` (``"unit04.dense_mpc"``).
    *probe_args, **probe_kwargs
        The probe call, as for :func:`fallback`.
    """
    from pathlib import Path

    if isinstance(reference, str):
        reference = _exercise_answer(reference)
    try:
        namespace = exercise_namespace(path)
    except ValueError:
        if verbose:
            print(f"note: {Path(path).name} was not found here; the cells below use "
                  "koopedu's reference implementation.")
        return unwrap(reference)
    student = namespace.get(function)
    if student is None:
        if verbose:
            print(f"note: {Path(path).name} defines no `{function}` yet; the cells below use "
                  "koopedu's reference implementation.")
        return unwrap(reference)
    return fallback(student, reference, *probe_args, name=f"{function} (from {Path(path).name})",
                    verbose=verbose, **probe_kwargs)


def answers(table: dict[str, Callable]) -> Callable[[str], Callable]:
    """The ``reference(exercise)`` function of a unit's checks module, from its table of
    koopedu's implementations (``{"exercise name": function}``).

    ``reference(name)`` hands the cells that use an exercise koopedu's implementation (for
    :func:`fallback`); like the library functions it stands for, it is refused to the
    learner's code while that exercise is checked. An unknown name raises ``ValueError``
    listing the known ones.
    """
    table = dict(table)

    def reference(exercise: str) -> Callable:
        """koopedu's implementation of one of this unit's exercises (for ``fallback``);
        like the library functions it stands for, it is refused to your code while that
        exercise is checked."""
        if exercise not in table:
            raise ValueError(f"`exercise` must be one of {sorted(table)}, got {exercise!r}")
        return live(table[exercise])

    return reference
