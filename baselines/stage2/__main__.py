"""``python -m baselines.stage2`` (see ``baselines.stage2.cli``)."""

from baselines.common.extras import exit_on_missing_extra

with exit_on_missing_extra("python -m baselines.stage2"):
    from baselines.stage2.cli import main

    main()
