"""Release: the student version of each master, the way ``nbgrader generate_assignment``
would make it, with koopedu's leak check (the rules are listed in :mod:`koopedu.course`).

:func:`release_notebook` turns one master (an nbformat notebook) into its student
version or raises a :class:`~koopedu.course.markers.ReleaseError` listing every broken
rule; :func:`release` does it for a folder, writing only what changed, or with
``check=True`` only reports drift.
"""

from __future__ import annotations

import copy
import json
import os
import platform
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from .markers import (
    BEGIN_HIDDEN,
    BEGIN_SOLUTION,
    CODE_STUB,
    END_HIDDEN,
    END_SOLUTION,
    MASTER_PATTERN,
    STUB_PREFIX,
    TEXT_STUB,
    Problem,
    ReleaseError,
    _indent,
    _marker,
    _nbgrader,
    _source,
    trivial_line,
)

__all__ = ["ReleaseReport", "release_notebook", "release", "notebook_text",
           "LAB_KERNELSPEC", "LAB_LANGUAGE_INFO"]

# What JupyterLab 4 writes once an ipykernel kernel has started (its kernel_info reply).
# A student notebook with less is marked modified the moment it is opened.
LAB_KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python",
                  "name": "python3"}
LAB_LANGUAGE_INFO = {"codemirror_mode": {"name": "ipython", "version": 3},
                     "file_extension": ".py", "mimetype": "text/x-python", "name": "python",
                     "nbconvert_exporter": "python", "pygments_lexer": "ipython3"}


# --------------------------------------------------------------------------- one notebook


@dataclass
class _CellResult:
    lines: list[str]                       # student lines
    secret: list[tuple[int, str]]          # (1-based master line, text) inside regions
    public: list[str]                      # master lines outside regions


def _release_cell(cell, index: int, name: str, problems: list[Problem]) -> _CellResult:
    """Transform one cell's source; append rule violations to ``problems``."""
    ctype = cell.get("cell_type")
    meta = _nbgrader(cell)
    is_solution = bool(meta.get("solution", False))
    is_grade = bool(meta.get("grade", False))
    cid = cell.get("id")

    def fail(line: int, message: str) -> None:
        problems.append(Problem(name, index, line, message, cid))

    lines = _source(cell).split("\n")
    out: list[str] = []
    secret: list[tuple[int, str]] = []
    public: list[str] = []
    region: str | None = None             # BEGIN_SOLUTION or BEGIN_HIDDEN while inside
    region_start = 0
    stub_allowed = False
    stub: list[str] = []
    indent = ""
    found_solution = False

    def close_solution() -> None:
        if ctype == "code":
            body = stub if stub else [CODE_STUB[1]]
            out.extend([indent + CODE_STUB[0]] + [indent + s for s in body])
        else:
            out.append(indent + TEXT_STUB)

    for lineno, line in enumerate(lines, start=1):
        mark = _marker(line)
        if mark is not None and line.strip() != mark:
            fail(lineno, f"malformed marker {line.strip()!r}: write exactly {mark!r} on its "
                         "own line")
            continue
        if mark in (BEGIN_SOLUTION, BEGIN_HIDDEN):
            if region is not None:
                fail(lineno, f"nested {mark!r} inside the {region!r} region opened at line "
                             f"{region_start}")
                continue
            if ctype not in ("code", "markdown"):
                fail(lineno, f"{mark!r} in a {ctype} cell (only code and markdown cells)")
            if mark == BEGIN_SOLUTION and not is_solution:
                fail(lineno, f"{BEGIN_SOLUTION!r} in a cell without nbgrader metadata "
                             '"solution": true')
            if mark == BEGIN_HIDDEN and not is_grade:
                fail(lineno, f"{BEGIN_HIDDEN!r} in a cell without nbgrader metadata "
                             '"grade": true')
            region, region_start, indent = mark, lineno, _indent(line)
            stub_allowed, stub = mark == BEGIN_SOLUTION, []
            found_solution |= mark == BEGIN_SOLUTION
            continue
        if mark in (END_SOLUTION, END_HIDDEN):
            opening = BEGIN_SOLUTION if mark == END_SOLUTION else BEGIN_HIDDEN
            if region != opening:
                fail(lineno, f"{mark!r} without a matching {opening!r}"
                     + (f" (the open region is {region!r} from line {region_start})"
                        if region else ""))
                continue
            if region == BEGIN_SOLUTION:
                close_solution()
            region = None
            continue
        if region is None:
            out.append(line)
            public.append(line.strip())
            if line.strip().startswith(STUB_PREFIX):
                fail(lineno, f"{STUB_PREFIX!r} outside a solution region")
            continue
        # inside a region
        if line.strip().startswith(STUB_PREFIX):
            if not stub_allowed or ctype != "code":
                fail(lineno, f"{STUB_PREFIX!r} must be the first line(s) right after "
                             f"{BEGIN_SOLUTION!r} in a code cell")
            else:
                # drop the one space after the colon; deeper indentation is the stub's own
                rest = line.strip()[len(STUB_PREFIX):]
                code = (rest[1:] if rest.startswith(" ") else rest).rstrip()
                if not code.strip():
                    fail(lineno, f"empty {STUB_PREFIX!r} line")
                stub.append(code)
            continue
        stub_allowed = False
        secret.append((lineno, line))

    if region is not None:
        fail(region_start, f"{region!r} is never closed")
        if region == BEGIN_SOLUTION:
            close_solution()

    if is_solution and not found_solution and ctype in ("code", "markdown"):
        # nbgrader replaces a solution cell without markers as a whole
        secret = [(i, line) for i, line in enumerate(lines, start=1)]
        public = []
        out = list(CODE_STUB) if ctype == "code" else [TEXT_STUB]
    if len(out) != len(lines) or out != lines:
        while out and not out[-1].strip():
            out.pop()
    return _CellResult(out, secret, public)


def _lock(cell) -> None:
    """nbgrader's LockCells: check and read-only cells locked, solution cells undeletable."""
    meta = _nbgrader(cell)
    if meta.get("solution", False):
        cell.metadata["deletable"] = False
    elif meta.get("grade", False) or meta.get("locked", False):
        cell.metadata["deletable"] = False
        cell.metadata["editable"] = False


def release_notebook(nb: nbformat.NotebookNode, *, name: str = "<notebook>"
                     ) -> nbformat.NotebookNode:
    """Return the student version of a master notebook (the master is not modified).

    Parameters
    ----------
    nb : nbformat.NotebookNode
        The master, nbformat 4 (as returned by ``nbformat.read(path, as_version=4)``).
    name : str
        Used in error messages (the master's file name).

    Returns
    -------
    nbformat.NotebookNode
        Solutions replaced by stubs, hidden tests removed, outputs and execution counts
        cleared, check cells locked, notebook metadata as JupyterLab writes it
        (``LAB_KERNELSPEC``, ``LAB_LANGUAGE_INFO`` and the Python version), everything
        else (including nbgrader metadata) kept.

    Raises
    ------
    ReleaseError
        Listing every broken rule (see the module docstring), each with the notebook,
        the cell index (0-based), the cell id and the line (1-based).
    """
    if not isinstance(nb, dict) or "cells" not in nb:
        raise ValueError(f"`nb` must be an nbformat notebook, got {type(nb).__name__}")
    if nb.get("nbformat") != 4:
        raise ValueError(f"`nb` must be nbformat 4, found nbformat {nb.get('nbformat')}")
    student = copy.deepcopy(nb)
    problems: list[Problem] = []
    results = []
    for i, cell in enumerate(student.cells):
        res = _release_cell(cell, i, name, problems)
        results.append(res)
        cell.source = "\n".join(res.lines)
        if cell.get("cell_type") == "code":
            cell.outputs = []
            cell.execution_count = None
        elif cell.get("metadata", {}).get("nbgrader", {}).get("solution"):
            cell.pop("attachments", None)             # an attached image can be an answer too
        cell.metadata.pop("execution", None)          # nbclient timing records
        cell.metadata.pop("collapsed", None)
        cell.metadata.pop("scrolled", None)
        _lock(cell)
    student.metadata.pop("widgets", None)             # saved widget state
    _lab_metadata(student)
    problems.extend(_metadata_problems(nb, name))
    problems.extend(_leaks(student, results, name))
    for i, cell in enumerate(student.cells):          # belt and braces
        for lineno, line in enumerate(cell.source.split("\n"), start=1):
            if _marker(line) is not None and not any(
                    p.cell == i for p in problems):
                problems.append(Problem(name, i, lineno, f"marker {line.strip()!r} left in "
                                        "the student notebook", cell.get("id")))
    if problems:
        raise ReleaseError(problems)
    return student


def _lab_metadata(nb) -> None:
    """Notebook metadata as JupyterLab writes it (kernelspec, full language_info).

    The Python ``version`` is the master's, else the releasing interpreter's; JupyterLab
    replaces it with the learner's kernel's (so only a learner on another Python sees
    the notebook marked modified on opening).
    """
    info = nb.metadata.get("language_info", {})
    version = info.get("version") or platform.python_version()
    kernel = nb.metadata.get("kernelspec", {})
    if kernel.get("name", "python3") == "python3":
        nb.metadata["kernelspec"] = dict(LAB_KERNELSPEC)
    nb.metadata["language_info"] = {**LAB_LANGUAGE_INFO, "version": version}


def _without_python_version(text: str) -> str:
    """A notebook's text with its ``language_info.version`` removed (for drift checks)."""
    try:
        nb = json.loads(text)
        nb.get("metadata", {}).get("language_info", {}).pop("version", None)
    except (ValueError, AttributeError):
        return text
    return json.dumps(nb, sort_keys=True)


def _metadata_problems(nb, name: str) -> list[Problem]:
    """nbgrader's own requirements, so the master also works as nbgrader source."""
    problems = []
    seen: dict[str, int] = {}
    for i, cell in enumerate(nb.cells):
        meta = _nbgrader(cell)
        if not any(meta.get(k, False) for k in ("solution", "grade", "locked", "task")):
            continue
        gid = meta.get("grade_id")
        if not gid:
            problems.append(Problem(name, i, 0, "nbgrader cell without a grade_id",
                                    cell.get("id")))
        elif gid in seen:
            problems.append(Problem(name, i, 0, f"duplicate nbgrader grade_id {gid!r} (also "
                                    f"cell {seen[gid]})", cell.get("id")))
        else:
            seen[gid] = i
        if meta.get("grade", False):
            points = meta.get("points")
            if not isinstance(points, (int, float)) or isinstance(points, bool) or points < 0:
                problems.append(Problem(name, i, 0, "nbgrader grade cell needs \"points\" >= 0, "
                                        f"found {points!r}", cell.get("id")))
    return problems


def _leaks(student, results: list[_CellResult], name: str) -> list[Problem]:
    """Non-trivial solution / hidden-test lines that appear verbatim in the student version."""
    public = {s for r in results for s in r.public}
    secret: dict[str, tuple[int, int]] = {}
    for ci, r in enumerate(results):
        for lineno, line in r.secret:
            s = line.strip()
            if not trivial_line(s) and s not in public:
                secret.setdefault(s, (ci, lineno))
    problems = []
    if not secret:
        return problems
    for ci, cell in enumerate(student.cells):
        for lineno, line in enumerate(cell.source.split("\n"), start=1):
            s = line.strip()
            if s in secret:
                mc, ml = secret[s]
                problems.append(Problem(
                    name, ci, lineno,
                    f"solution text leaks into the student notebook: {s!r} (from the region "
                    f"in master cell {mc}, line {ml})", cell.get("id")))
    return problems


# --------------------------------------------------------------------------- a folder


def notebook_text(nb: nbformat.NotebookNode) -> str:
    """The exact text :func:`nbformat.write` writes for ``nb`` (used to compare files)."""
    text = nbformat.writes(nb)
    return text if text.endswith("\n") else text + "\n"


@dataclass
class ReleaseReport:
    """What :func:`release` did (or, with ``check=True``, would do).

    Attributes
    ----------
    source, dest : Path
    notebooks : list of Path
        Every student notebook (in ``dest``) released from a master.
    changed : list of Path
        Student notebooks whose content differs from what was on disk (written, unless
        ``check``).
    missing : list of Path
        Student notebooks that did not exist (written, unless ``check``).
    extra : list of Path
        ``NN_*.ipynb`` files in ``dest`` without a master (deleted, unless ``check``).
    check : bool
    expected : list of Path
        The files of stored expected values written (one per unit).
    """

    source: Path
    dest: Path
    notebooks: list[Path] = field(default_factory=list)
    changed: list[Path] = field(default_factory=list)
    missing: list[Path] = field(default_factory=list)
    extra: list[Path] = field(default_factory=list)
    check: bool = False
    expected: list[Path] = field(default_factory=list)

    @property
    def drift(self) -> bool:
        """True if ``dest`` did not (before this call) equal the release of ``source``."""
        return bool(self.changed or self.missing or self.extra)

    def text(self) -> str:
        lines = []
        if self.check:
            for p in self.changed:
                lines.append(f"drift: {p} differs from the release of its master")
            for p in self.missing:
                lines.append(f"missing: {p} (no student version of its master)")
            for p in self.extra:
                lines.append(f"extra: {p} has no master in {self.source}")
            if self.drift:
                lines.append(f"{self.dest} is out of date: run `koopedu release --source "
                             f"{self.source} --dest {self.dest}`")
            else:
                lines.append(f"{self.dest} is up to date with {self.source} "
                             f"({len(self.notebooks)} notebooks)")
        else:
            for p in self.missing + self.changed:
                lines.append(f"wrote {p}")
            for p in self.extra:
                lines.append(f"removed {p} (no master)")
            if self.expected:
                lines.append(f"stored the public checks' expected values of "
                             f"{len(self.expected)} units in {self.expected[0].parent}")
            lines.append(f"released {len(self.notebooks)} notebooks from {self.source} to "
                         f"{self.dest} ({len(self.missing) + len(self.changed)} written)")
        return "\n".join(lines)


def release(source: str | os.PathLike = "solutions", dest: str | os.PathLike = "notebooks",
            check: bool = False, expected: str | os.PathLike | None = None) -> ReleaseReport:
    """Release every master ``source/NN_*.ipynb`` to ``dest/NN_*.ipynb``.

    Parameters
    ----------
    source : path
        Folder of masters.
    dest : path
        Folder of student notebooks (created if needed).
    check : bool
        Write nothing; report whether ``dest`` equals the release of ``source``
        (``report.drift``). Here and when deciding what to write, a student notebook
        that differs only in ``language_info.version`` (released on another Python)
        counts as unchanged.
    expected : path, optional
        Where to store the public checks' expected values, computed by the masters' own
        answers (:func:`koopedu.course.checks._expected.record`; the ``koopedu release``
        command stores them in the package, ``koopedu/course/checks/expected/``). Not
        written with ``check``.

    Returns
    -------
    ReleaseReport

    Raises
    ------
    ValueError
        If ``source`` is not a folder or holds no masters.
    ReleaseError
        If any master breaks a release rule (all masters are checked before anything
        is written, so a failed release leaves ``dest`` untouched).
    """
    src, dst = Path(source), Path(dest)
    if not src.is_dir():
        raise ValueError(f"`source` must be a folder of master notebooks, found {src}")
    masters = sorted(src.glob(MASTER_PATTERN))
    if not masters:
        raise ValueError(f"`source` {src} holds no master notebooks ({MASTER_PATTERN})")
    report = ReleaseReport(src, dst, check=bool(check))
    texts: dict[Path, str] = {}
    problems: list[Problem] = []
    for path in masters:
        nb = nbformat.read(path, as_version=4)
        try:
            student = release_notebook(nb, name=str(path))
        except ReleaseError as err:
            problems.extend(err.problems)
            continue
        texts[dst / path.name] = notebook_text(student)
    if problems:
        raise ReleaseError(problems)
    for target, text in texts.items():
        report.notebooks.append(target)
        if not target.exists():
            report.missing.append(target)
        elif (_without_python_version(target.read_text(encoding="utf-8"))
              != _without_python_version(text)):
            report.changed.append(target)
    if dst.is_dir():
        report.extra = sorted(p for p in dst.glob(MASTER_PATTERN) if p not in texts)
    if not check:
        dst.mkdir(parents=True, exist_ok=True)
        for target in report.missing + report.changed:
            nbformat.write(nbformat.reads(texts[target], as_version=4), target)
        for p in report.extra:
            p.unlink()
        if expected is not None:
            from .checks._expected import record

            report.expected = sorted(record(masters, expected).values())
    return report
