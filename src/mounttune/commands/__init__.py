"""Sub-commands of the ``mounttune`` CLI, one module each (see :mod:`mounttune.cli`)."""
