"""Shared fixtures of the simulator tests."""

from __future__ import annotations

from typing import Any

import pytest


@pytest.fixture(scope='module')
def provider() -> Any:
    """The ALFRED replica provider over the configured data directory."""
    from amslam_sim.alfred import replica as alfred_replica

    return alfred_replica.provider()
