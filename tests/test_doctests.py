"""The docstring examples of every installed navexplain module run as doctests."""

import doctest
import importlib
import pkgutil

import navexplain
import pytest


def _modules() -> list[str]:
    names = [navexplain.__name__]
    for info in pkgutil.walk_packages(navexplain.__path__, prefix=f"{navexplain.__name__}."):
        if not info.name.endswith(".__main__"):  # running it is the command line
            names.append(info.name)
    return names


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
