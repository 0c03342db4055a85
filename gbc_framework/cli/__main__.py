"""``python -m gbc_framework.cli``: the ``gbc`` command."""

from . import main

raise SystemExit(main())
