"""``python -m impactpb``: the command line of :mod:`impactpb.cli`."""

import sys

from impactpb.cli import main

if __name__ == "__main__":
    sys.exit(main())
