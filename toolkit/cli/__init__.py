"""The `sumie` command: one module per command group (the entry point is `main`)."""

from toolkit.cli.main import main

__all__ = ["main"]
