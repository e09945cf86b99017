"""``python -m are_evo.cli``: the ``are`` command line."""

import sys

from are_evo.cli import main

sys.exit(main())
