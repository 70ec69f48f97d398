import sys

from autopilot.gcs.cli import main

sys.exit(main())
