"""``python -m baselines.mocap`` (see ``baselines.mocap.cli``)."""

import sys

from baselines.common.extras import exit_on_missing_extra

with exit_on_missing_extra("python -m baselines.mocap"):
    from baselines.mocap.cli import main

    status = main()
sys.exit(status)
