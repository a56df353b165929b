"""The examples in the public docstrings run and print what they say (float64 on, as
the conftest sets it; ``...`` in an expected output matches anything)."""

import doctest
import importlib

import pytest

MODULES = ("frisbee_jax.throw", "frisbee_jax.discs", "frisbee_jax.simulation",
           "frisbee_jax.outcomes")  # fmt: skip


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    tests = [t for t in doctest.DocTestFinder().find(module) if t.examples]
    assert tests, f"{name} has no examples"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
