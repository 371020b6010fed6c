"""``python -m raymarch`` is the ``raymarch`` command."""

import sys

from raymarch.cli import main

sys.exit(main())
