"""``python -m tyremodal.explorer.cli``: the ``tyremodal`` command."""

import sys

from . import main

sys.exit(main())
