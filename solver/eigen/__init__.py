"""Modes about the static state: eigen-solvers by symmetry, the modal basis."""
