"""``python -m amslam_learning.local_map eval|sample`` (see :mod:`.cli`)."""

import sys

from .cli import main

sys.exit(main())
