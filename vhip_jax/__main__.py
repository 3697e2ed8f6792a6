import sys

from vhip_jax.cli import console_main

sys.exit(console_main())
