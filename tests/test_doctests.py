"""Every Examples section in the packages runs, in make test, and gives what it shows."""

import doctest
import importlib
import pkgutil

import pytest

PACKAGES = ("drumflow_base", "dem_cases", "postproc", "model", "drumflow")


def _modules():
    names = []
    for package in PACKAGES:
        root = importlib.import_module(package)
        names.append(package)
        names += [m.name for m in pkgutil.walk_packages(root.__path__, package + ".") if not m.name.endswith("__main__")]
    return names


MODULES = _modules()


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_the_examples_are_found():
    """A runner that found no examples would pass on anything: count them."""
    attempted = sum(doctest.testmod(importlib.import_module(n), report=False,
                                    optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE).attempted
                    for n in MODULES)
    assert attempted >= 190
    assert "drumflow_base.stats" in MODULES and "drumflow.campaign.verdicts" in MODULES
