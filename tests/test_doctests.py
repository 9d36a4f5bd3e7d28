"""Run the Examples sections of the library's docstrings."""

import doctest
import importlib
import pkgutil

import pytest

import koopedu

MODULES = sorted(m.name for m in pkgutil.walk_packages(koopedu.__path__, "koopedu."))


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} doctest(s) failed in {name}"
