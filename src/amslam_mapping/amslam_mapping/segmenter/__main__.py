"""``python -m amslam_mapping.segmenter train|eval``."""

import sys

from .cli import main

sys.exit(main())
