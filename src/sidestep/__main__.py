"""``python -m sidestep``: the ``sidestep`` command line."""

from .cli import main

raise SystemExit(main())
