"""``python -m baselines.stage3`` (see ``baselines.stage3.cli``)."""

from baselines.common.extras import exit_on_missing_extra

with exit_on_missing_extra("python -m baselines.stage3"):
    from baselines.stage3.cli import main

    main()
