"""``python -m amslam_mapping.neural_predictor train`` (see :mod:`.cli`)."""

import sys

from .cli import main

sys.exit(main())
