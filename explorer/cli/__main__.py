"""``python -m explorer.cli``: the ``tyremodal`` command."""

import sys

from . import main

sys.exit(main())
