"""``python -m amslam_interaction.interaction_transformer``: see :mod:`.cli`."""

import sys

from .cli import main

sys.exit(main())
