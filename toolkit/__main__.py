"""`python -m toolkit` is the `sumie` command."""

from toolkit.cli import main

raise SystemExit(main())
