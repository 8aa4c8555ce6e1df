"""pytest configuration shared by every Python test: hypothesis profiles and common fixtures."""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[2]

# default (make test, CI): 2000 examples drawn from a fixed seed (derandomize), so a verdict depends on the code,
# not on the draw; `HYPOTHESIS_PROFILE=explore` draws fresh random examples (5000) to hunt for new failures,
# whose minimal cases then become @example lines
settings.register_profile("default", max_examples=2000, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=5000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("quick", max_examples=200, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT
