"""The toolkit's loggers ("sumie.*"), with the command line's verbosity applied from the first
one made: a command that logs nothing never imports logging (7 ms of every start-up)."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import logging

_verbosity: tuple[int, bool] | None = None  # (verbose, quiet) from the command line; None: the caller's own set-up


def configure(verbose: int, quiet: bool) -> None:
    """Warnings by default, -v info, -vv debug, -q errors, as "sumie: message" lines on stderr:
    now if logging is loaded already, else when `logger` first makes a toolkit logger."""
    global _verbosity
    _verbosity = (verbose, quiet)
    if "logging" in sys.modules:
        _apply(verbose, quiet)


def logger(name: str) -> logging.Logger:
    """The logger "sumie.<name>", with the command line's verbosity when it set one."""
    import logging

    if _verbosity is not None:
        _apply(*_verbosity)
    return logging.getLogger(f"sumie.{name}")


def _apply(verbose: int, quiet: bool) -> None:
    import logging

    root = logging.getLogger("sumie")
    root.setLevel(logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)])
    if not root.handlers:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("sumie: %(message)s"))
        root.addHandler(handler)
