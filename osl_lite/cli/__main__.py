"""`python -m osl_lite.cli`: the osl-lite command."""

import sys

from osl_lite.cli import main

sys.exit(main())
