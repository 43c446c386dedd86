"""Shared test set-up: a private, empty disk cache for the whole session, and the ``slow`` marker.

Tests marked ``slow`` (long physics checks, browser and install tests) are deselected by default,
so that ``python -m pytest`` on a laptop is a quick run; they run when the environment variable
``CI`` is set (``.ci/run`` exports ``CI=1`` and runs the README's command), with ``--run-slow``,
with an explicit ``-m`` expression, or when a test is named by its node id (``file::test``).
"""

from __future__ import annotations

import os

import pytest


def _ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def pytest_addoption(parser):
    parser.addoption(
        "--run-slow",
        action="store_true",
        default=False,
        help="also run the tests marked slow (the default when CI is set)",
    )


def _run_slow(config) -> bool:
    named = any("::" in str(a) for a in config.args)
    return _ci() or config.getoption("--run-slow") or bool(config.getoption("-m")) or named


def pytest_report_header(config):
    if _run_slow(config):
        return "slow tests: included"
    return "slow tests: deselected (quick local run; --run-slow or CI=1 runs everything)"


def pytest_collection_modifyitems(config, items):
    if _run_slow(config):
        return
    slow = [item for item in items if item.get_closest_marker("slow") is not None]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if item.get_closest_marker("slow") is None]


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("TYREMODAL_CACHE", str(tmp_path_factory.mktemp("cache")))
    yield
    mp.undo()
