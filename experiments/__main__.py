"""``python -m experiments NAME [options]``: run one benchmark."""

import sys

from experiments.commands import main

sys.exit(main())
