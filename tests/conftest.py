"""Session-wide: under an ``OPENBLAS_CORETYPE`` this CPU cannot execute, every test is skipped with
the reason (:mod:`blasguard`) instead of pytest dying of SIGILL at the first matrix product; and
``--stock``: the tests marked ``stock`` only, each page served in stock mode (``FTC_STOCK=1``, app/stock.py)."""
import os

import pytest
from blasguard import unusable_coretype


def pytest_addoption(parser):
    parser.addoption("--stock", action="store_true",
                     help="run only the tests marked stock, the page served in stock mode (FTC_STOCK=1: no "
                          "performance patch, no pool)")


def pytest_configure(config):
    if config.getoption("--stock"):
        os.environ["FTC_STOCK"] = "1"               # every panel serve the tests start inherits it


def pytest_collection_modifyitems(config, items):
    if config.getoption("--stock"):
        stock = [item.get_closest_marker("stock") is not None for item in items]
        config.hook.pytest_deselected(items=[item for item, kept in zip(items, stock) if not kept])
        items[:] = [item for item, kept in zip(items, stock) if kept]
    reason = unusable_coretype()
    if reason:
        for item in items:
            item.add_marker(pytest.mark.skip(reason=reason))
