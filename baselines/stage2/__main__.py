"""``python -m baselines.stage2`` (see ``baselines.stage2.cli``)."""

from baselines.common.commands import one_line_errors

with one_line_errors("python -m baselines.stage2"):
    from baselines.stage2.cli import main

    main()
