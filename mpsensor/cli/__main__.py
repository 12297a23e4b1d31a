"""``python -m mpsensor.cli``: the ``mpsensor`` command."""

import sys

from mpsensor.cli.parser import main

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
