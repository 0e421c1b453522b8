"""The ``fuzzy-avoid`` command line: argument parsing only, one module per command."""

from fuzzy_avoid.cli.app import main

__all__ = ["main"]
