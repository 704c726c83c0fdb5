"""``python -m rotor_id.cli``: the same as the ``rotor-id`` console script."""

import sys

from . import main

sys.exit(main())
