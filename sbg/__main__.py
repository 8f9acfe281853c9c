"""``python -m sbg``: the ``sbg`` command."""
import sys

from .cli import main

sys.exit(main())
