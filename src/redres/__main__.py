"""``python -m redres`` runs the command line."""

from redres.cli import run_main

run_main()
