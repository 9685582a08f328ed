"""Solvers: one subpackage or module per method family."""
