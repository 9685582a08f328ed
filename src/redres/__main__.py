"""``python -m redres`` runs the command line."""

from redres.cli import run_main

if __name__ == "__main__":  # a spawned worker process imports this module again: no second run
    run_main()
