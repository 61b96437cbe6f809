"""Marks of the tests that read ALFRED's data (skipped, with the reason, when it is missing)."""

from __future__ import annotations

import pytest

from amslam_sim.alfred import data as alfred_data

NEEDS_ALFRED = [
    pytest.mark.data,
    pytest.mark.skipif(not alfred_data.has_data(),
                       reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)'),
]
