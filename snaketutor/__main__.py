"""``python -m snaketutor``: the command line (:mod:`snaketutor.cli`)."""

import signal
import sys

from .cli import main

if __name__ == "__main__":
    code = main()           # Ctrl-C during the work is handled there (exit code 130)
    # the work is done, its outputs complete: a Ctrl-C from now on must not turn the exit
    # into a death by SIGINT
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)
