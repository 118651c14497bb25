"""``python -m baselines.stage3`` (see ``baselines.stage3.cli``)."""

from baselines.common.commands import one_line_errors

with one_line_errors("python -m baselines.stage3"):
    from baselines.stage3.cli import main

    main()
