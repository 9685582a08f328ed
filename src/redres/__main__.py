"""``python -m redres`` runs the command line."""

import sys

from redres.cli import main

if __name__ == "__main__":  # a spawned worker process imports this module again: no second run
    sys.exit(main())
