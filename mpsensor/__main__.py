"""``python -m mpsensor``: the ``mpsensor`` command (the same as the console script)."""

import sys

from mpsensor._console import main

if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
