"""``python -m sphstudy`` is the ``sphstudy`` command."""
import sys

from .cli import main

sys.exit(main())
