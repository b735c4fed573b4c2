"""``python -m mavboat``: the same command line as the ``mavboat`` script."""

import sys

from mavboat.cli import main

sys.exit(main())
