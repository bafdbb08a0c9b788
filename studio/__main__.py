"""``python -m studio``: the ``studio`` command (:func:`studio.cli.main`)."""

import sys

from studio.cli import main

if __name__ == "__main__":  # the lab's pool workers import the main module again (as __mp_main__)
    sys.exit(main())
