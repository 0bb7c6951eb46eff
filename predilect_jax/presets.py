"""The presets' tables, from the config floor (``config.presets``), where they live: the
configs are built from them there. Importable from here as before."""

from predilect_jax.config.presets import *  # noqa: F401,F403
from predilect_jax.config.presets import (  # noqa: F401  (names star-import leaves out)
    _LITERAL, _PAPER, _SMOKE, _TABLES)
