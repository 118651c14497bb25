"""``python -m baselines.mpo`` (see ``baselines.mpo.cli``)."""

from baselines.common.extras import exit_on_missing_extra

if __name__ == "__main__":
    with exit_on_missing_extra("python -m baselines.mpo"):
        from baselines.mpo.cli import main

        main()
