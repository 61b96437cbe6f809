#!/usr/bin/env python3
"""Start the AMSLAM node graph and drive it: `python orchestrate.py {up,episode,eval} --help`.

Runs inside the project's .venv (made by `make venv`); started with another interpreter, it
re-executes itself with .venv/bin/python.
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV_PYTHON = ROOT / '.venv' / 'bin' / 'python'


def _in_venv() -> bool:
    return Path(sys.prefix).resolve() == (ROOT / '.venv').resolve()


if __name__ == '__main__':
    if not _in_venv():
        if not VENV_PYTHON.exists():
            sys.exit('orchestrate.py: no .venv here yet; run `make venv` (or `make episode`) first')
        os.execv(str(VENV_PYTHON), [str(VENV_PYTHON), *sys.argv])
    from amslam_bringup.orchestrate import main

    sys.exit(main())
