"""The release rules' vocabulary: nbgrader's markers, koopedu's stub line, and the error
that lists every broken rule with its notebook, cell and line.

A marker is recognised by the same substrings nbgrader looks for (``BEGIN SOLUTION``,
``END HIDDEN TESTS`` ...), so both tools agree on which lines are markers; a marker line
must then be exactly the canonical form.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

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
    "trivial_line",
]

BEGIN_SOLUTION = "### BEGIN SOLUTION"
END_SOLUTION = "### END SOLUTION"
BEGIN_HIDDEN = "### BEGIN HIDDEN TESTS"
END_HIDDEN = "### END HIDDEN TESTS"
STUB_PREFIX = "### STUB:"
CODE_STUB = ("# YOUR CODE HERE", "raise NotImplementedError()")
TEXT_STUB = "YOUR ANSWER HERE"
MASTER_PATTERN = "[0-9][0-9]_*.ipynb"

# the substring that makes a line a marker -> its canonical form
_KEYWORDS = {
    "BEGIN SOLUTION": BEGIN_SOLUTION,
    "END SOLUTION": END_SOLUTION,
    "BEGIN HIDDEN TESTS": BEGIN_HIDDEN,
    "END HIDDEN TESTS": END_HIDDEN,
}
_TRIVIAL = frozenset({
    "return", "return None", "pass", "break", "continue", "else:", "try:", "finally:",
    "except Exception:", '"""', "'''", "...", "else", "plt.show()", "fig", "None",
})
_PUNCTUATION = re.compile(r"[\s()\[\]{},:;.`$*\-=|>]*")


@dataclass(frozen=True)
class Problem:
    """One broken release rule, located for a human.

    Attributes
    ----------
    notebook : str
        File name (or ``"<notebook>"`` for an in-memory notebook).
    cell : int
        0-based index of the cell in ``nb.cells``.
    line : int
        1-based line within that cell's source (0 for the whole cell).
    message : str
    cell_id : str or None
    """

    notebook: str
    cell: int
    line: int
    message: str
    cell_id: str | None = None

    def __str__(self) -> str:
        where = f"{self.notebook}: cell {self.cell}"
        if self.cell_id:
            where += f" (id {self.cell_id})"
        if self.line:
            where += f", line {self.line}"
        return f"{where}: {self.message}"


class ReleaseError(ValueError):
    """A master breaks a release rule; ``problems`` lists every one found."""

    def __init__(self, problems: Sequence[Problem]):
        self.problems = list(problems)
        n = len(self.problems)
        head = f"release failed: {n} problem{'s' if n != 1 else ''}"
        super().__init__(head + "\n" + "\n".join(f"  {p}" for p in self.problems))


# --------------------------------------------------------------------------- reading cells


def trivial_line(line: str) -> bool:
    """True for a line too generic to count as leaked solution text.

    Blank lines, comments (``# ...``, which in markdown also covers headings), lines made
    only of brackets and punctuation, lines shorter than 4 characters, and a few keywords
    (``return``, ``pass``, ``else:``, ``plt.show()`` ...).
    """
    s = line.strip()
    return (len(s) < 4 or s.startswith("#") or s in _TRIVIAL
            or _PUNCTUATION.fullmatch(s) is not None)


def _source(cell) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else src


def _nbgrader(cell) -> dict:
    meta = cell.get("metadata", {}).get("nbgrader", {})
    return meta if isinstance(meta, dict) else {}


def _marker(line: str) -> str | None:
    """The canonical marker a line is meant to be, or None for an ordinary line."""
    for key in ("BEGIN HIDDEN TESTS", "END HIDDEN TESTS", "BEGIN SOLUTION", "END SOLUTION"):
        if key in line:
            return _KEYWORDS[key]
    return None


def _indent(line: str) -> str:
    return line[: len(line) - len(line.lstrip())]
