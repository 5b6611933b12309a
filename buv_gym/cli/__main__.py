"""``python -m buv_gym.cli``: the buv-gym command line."""

import sys

from buv_gym.cli import main

sys.exit(main())
