"""``python -m baselines.analysis`` (see ``baselines.analysis.cli``)."""

from baselines.common.commands import one_line_errors

with one_line_errors("python -m baselines.analysis"):
    from baselines.analysis.cli import main

    main()
