"""``python -m baselines.mpo`` (see ``baselines.mpo.cli``)."""

from baselines.mpo.cli import main

if __name__ == "__main__":
    main()
