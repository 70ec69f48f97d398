"""``python -m sitl``: the plant's command line (serve, offline closed loop, demo, evaluation)."""

from __future__ import annotations

import sys

from sitl.cli import main

sys.exit(main())
