"""Shared test set-up: a private, empty disk cache for the whole session."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("TYREMODAL_CACHE", str(tmp_path_factory.mktemp("cache")))
    yield
    mp.undo()
