"""``python -m baselines.stage1`` (see ``baselines.stage1.cli``)."""

from baselines.common.extras import exit_on_missing_extra

if __name__ == "__main__":
    with exit_on_missing_extra("python -m baselines.stage1"):
        from baselines.stage1.cli import main

        status = main()
    raise SystemExit(status)
