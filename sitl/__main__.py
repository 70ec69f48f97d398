"""``python -m sitl``: the plant's command line (offline closed loop, demo; serve comes with the bridge)."""

from __future__ import annotations

import sys

from sitl.cli import main

sys.exit(main())
