"""``python -m baselines.mpo`` (see ``baselines.mpo.cli``)."""

from baselines.common.commands import one_line_errors

if __name__ == "__main__":
    with one_line_errors("python -m baselines.mpo"):
        from baselines.mpo.cli import main

        main()
