import sys

from vhip_jax.cli import main

sys.exit(main())
