"""``python -m sandtray.cli``: the ``sandtray`` command, for environments without the console script."""

import sys

from sandtray.cli import main

sys.exit(main())
