"""The machinery behind the exercise checks: a report of named cases, each passed or
failed with a message and a hint, and the fallback that keeps a notebook running when an
exercise is left undone.

A check never raises on a wrong answer (a learner's notebook must keep running); it
prints one line per case and returns a :class:`CheckReport` whose ``passed`` is False.
It says "public checks passed", never "all tests passed": the instructor's hidden
tests may still find something.
"""

from __future__ import annotations

import inspect
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field

__all__ = ["Case", "CheckReport", "run_check", "fallback", "not_done"]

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


def not_done(exc: BaseException) -> bool:
    """True if ``exc`` is the stub's ``NotImplementedError``: the exercise is not done yet."""
    return isinstance(exc, NotImplementedError)


def run_check(exercise: str, body: Callable[[Callable[..., None]], None], *,
              verbose: bool = True) -> CheckReport:
    """Run a check body and collect its cases into a report (printed if ``verbose``).

    ``body(case)`` calls ``case(name, passed, message="", hint="", stop=False)`` once per
    property. An exception escaping the body becomes a failed case: a
    ``NotImplementedError`` says the exercise is not done yet; any other error shows its
    type and message.
    """
    report = CheckReport(exercise)

    def case(name, passed, message="", hint="", stop=False):
        report.cases.append(Case(name, bool(passed), message, hint))
        if stop and not passed:
            raise _Stop

    try:
        body(case)
    except _Stop:
        pass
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
             **probe_kwargs) -> Callable:
    """Return the learner's function if it runs on a probe input, else the reference.

    Later cells call this so that a notebook keeps running with an exercise left undone::

        rbf = ke.checks.fallback(my_rbf, ke.RBF_TABLE["gauss"], np.ones(3), 1.0)

    A function that raises ``NotImplementedError`` (the stub) or any other error on the
    probe is replaced by ``reference``, and a line says so.

    Parameters
    ----------
    student, reference : callable
        The learner's function and koopedu's, with the same signature.
    *probe_args, **probe_kwargs
        The probe input, passed to ``student``.
    name : str, optional
        What the note calls the learner's function (default: its ``__name__``).

    Raises
    ------
    ValueError
        If ``student`` or ``reference`` is not callable.
    TypeError
        If a keyword in ``probe_kwargs`` is not a parameter of ``reference`` (a misspelt
        option, such as ``nmae=`` for ``name=``, is the caller's error, not the learner's).
    """
    for arg, fn in (("student", student), ("reference", reference)):
        if not callable(fn):
            raise ValueError(f"`{arg}` must be a function, got {type(fn).__name__}")
    _check_keywords(reference, probe_kwargs)
    label = name or getattr(student, "__name__", "your function")
    try:
        student(*probe_args, **probe_kwargs)
    except Exception as exc:  # noqa: BLE001
        why = "is not done yet" if not_done(exc) else f"raised {type(exc).__name__}: {exc}"
        print(f"note: {label} {why}; the cells below use koopedu's reference implementation.")
        return reference
    return student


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
