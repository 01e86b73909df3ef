"""`python -m orchestrator`: the acrobike command line."""

import sys

from .cli import main

sys.exit(main())
