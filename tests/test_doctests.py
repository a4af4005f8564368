"""Run the numpydoc ``Examples`` of the public ident and design modules as doctests.

Every module listed here is executed with :mod:`doctest` (NumPy 2 scalar reprs such as
``np.float64(1.0)`` are part of the expected output)."""
import doctest
import importlib

import pytest

MODULES = [
    "tuken.poly",
    "tuken.ident._checks", "tuken.ident.models", "tuken.ident.pmf", "tuken.ident.rls",
    "tuken.ident.srivc", "tuken.ident.identify", "tuken.ident.discretize", "tuken.ident.search",
    "tuken.ident.candidates", "tuken.ident.miso", "tuken.ident.experiments", "tuken.ident._fit",
    "tuken.ident.validation",
    "tuken.design._discrete", "tuken.design.desired", "tuken.design.placement", "tuken.design.feedforward",
    "tuken.design.report", "tuken.design.smith", "tuken.design.controller", "tuken.design.safe", "tuken.design.dissertation",
]


@pytest.mark.parametrize("name", MODULES)
def test_module_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS, verbose=False)
    assert res.failed == 0, f"{res.failed} of {res.attempted} examples failed in {name}"
