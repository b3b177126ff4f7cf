"""``python -m snaketutor``: the command line (:mod:`snaketutor.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
