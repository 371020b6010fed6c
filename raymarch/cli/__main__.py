"""``python -m raymarch.cli`` is the ``raymarch`` command."""

import sys

from .main import main

sys.exit(main())
