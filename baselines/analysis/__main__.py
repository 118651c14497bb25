"""``python -m baselines.analysis`` (see ``baselines.analysis.cli``)."""

from baselines.common.extras import exit_on_missing_extra

with exit_on_missing_extra("python -m baselines.analysis"):
    from baselines.analysis.cli import main

    main()
