"""``python -m sidestep.cli``: the ``sidestep`` command line."""

from .app import main

raise SystemExit(main())
