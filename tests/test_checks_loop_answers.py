"""The public checks of units 05 and 06 hold none of their exercises' answers (issue 15,
item 2): they compare with the masters' stored values and with properties, and never call
the library's loop (``ke.closed_loop``), its reference window or ``ke.belief.belief``."""

from __future__ import annotations

import ast
import importlib
import inspect

import pytest

import koopedu as ke
from koopedu import belief as _belief_module
from koopedu import loop as _loop_module

ANSWER_NAMES = {"closed_loop", "belief", "preview_window"}
ANSWER_OBJECTS = [ke.closed_loop, _loop_module.preview_window, _belief_module.belief]


def _names_used(source: str) -> set[str]:
    """Every name the code reads, imports or takes as an attribute (not strings)."""
    used: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Name):
            used.add(node.id)
        elif isinstance(node, ast.Attribute):
            used.add(node.attr)
        elif isinstance(node, ast.ImportFrom):
            used.update(alias.name for alias in node.names)
            used.update((node.module or "").split("."))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                used.update(alias.name.split("."))
    return used


@pytest.mark.parametrize("unit", ["unit05", "unit06"])
def test_the_loop_checks_call_no_answer_of_their_exercises(unit):
    module = importlib.import_module(f"koopedu.course.checks.{unit}")
    called = _names_used(inspect.getsource(module)) & ANSWER_NAMES
    assert not called, f"checks.{unit} uses the library's answer(s) {sorted(called)}"
    held = [name for name, value in vars(module).items()
            if any(value is answer for answer in ANSWER_OBJECTS)]
    assert not held, f"checks.{unit} holds the library's answer(s) as {held}"
