"""``python -m docking`` is the ``docking`` command."""

import sys

from .cli import main

sys.exit(main())
