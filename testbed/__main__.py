"""`python -m testbed` is the `testbed` command (how `testbed test` starts its runs)."""

import sys

from .cli import main

sys.exit(main())
