"""``python -m baselines.mocap`` (see ``baselines.mocap.cli``)."""

import sys

from baselines.common.commands import one_line_errors

with one_line_errors("python -m baselines.mocap"):
    from baselines.mocap.cli import main

    status = main()
sys.exit(status)
