"""``python -m rehab_dashboard``: the same as the ``rehab-dashboard`` command."""

import sys

from .cli import main

sys.exit(main())
