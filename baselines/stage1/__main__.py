"""``python -m baselines.stage1`` (see ``baselines.stage1.cli``)."""

from baselines.common.commands import one_line_errors

if __name__ == "__main__":
    with one_line_errors("python -m baselines.stage1"):
        from baselines.stage1.cli import main

        status = main()
    raise SystemExit(status)
