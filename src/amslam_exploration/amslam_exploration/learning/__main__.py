"""``python -m amslam_exploration.learning train|sample`` (see the package docs)."""

from __future__ import annotations

import sys

from .cli import main

sys.exit(main())
