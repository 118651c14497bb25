"""Train MPO on Pendulum-v1 (feed-forward by default, ``--lstm`` for the recurrent agent).

    python examples/train_mpo_pendulum.py --steps 30000 --checkpoint-dir runs/mpo_pendulum
    python examples/train_mpo_pendulum.py --smoke
"""

from baselines.common.commands import one_line_errors
from baselines.mpo.cli import main

if __name__ == "__main__":
    with one_line_errors("examples/train_mpo_pendulum.py"):  # torch: the train extra
        main(default_env="Pendulum-v1")
