"""``python -m amslam_interaction.task_reader train|eval`` (see :mod:`.cli`)."""

from .cli import main

raise SystemExit(main())
