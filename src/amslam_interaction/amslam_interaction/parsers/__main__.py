"""``python -m amslam_interaction.parsers train|eval`` (see ``cli``)."""

import sys

from .cli import main

sys.exit(main())
