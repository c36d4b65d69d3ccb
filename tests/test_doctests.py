"""The examples in the docstrings run (python-control style: examples are doctests)."""

import doctest
import importlib

import pytest

MODULES = ["hybrid", "hybrid.system", "hybrid.sets", "hybrid.solver", "hybrid.composite", "hybrid.symbolic",
           "docking.api", "docking.wind", "docking.vessel"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
