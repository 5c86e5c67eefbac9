"""Suite-wide fixtures."""

from __future__ import annotations

import os

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """The suite's own ``$XDG_CACHE_HOME``: the demonstrations, warm starts and own optima
    it computes are shared between its tests but never read from, or left in, the user's
    ``~/.cache/ascentgym`` (a stale entry there would hide a change from the tests)."""
    before = os.environ.get("XDG_CACHE_HOME")
    os.environ["XDG_CACHE_HOME"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if before is None:
        os.environ.pop("XDG_CACHE_HOME")
    else:
        os.environ["XDG_CACHE_HOME"] = before
