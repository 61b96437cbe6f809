"""``python -m amslam_learning.exploration dataset|eval|areas|prior`` (see :mod:`.cli`)."""

from __future__ import annotations

import sys

from .cli import main

sys.exit(main())
