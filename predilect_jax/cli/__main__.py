"""``python -m predilect_jax.cli``: the ``predilect`` command (``main.main``)."""

import sys

from predilect_jax.cli.main import main

sys.exit(main())
