"""``python -m redres`` runs the command line."""

import sys

from redres.cli import main

sys.exit(main())
