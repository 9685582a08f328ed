"""Self-motion solvers for planar arms: exact sequential optimum and dynamic programming."""
