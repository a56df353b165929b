"""``python -m frisbee_jax.cli``: the same as the ``frisbee`` console script."""

import sys

from . import main

sys.exit(main())
