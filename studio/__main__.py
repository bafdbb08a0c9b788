"""``python -m studio``: the ``studio`` command (:func:`studio.cli.main`)."""

import sys

from studio.cli import main

sys.exit(main())
