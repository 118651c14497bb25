"""baselines package: the paper's training pipeline (Stages 1-3), MPO, analysis."""

from football_env.gl import choose_backend

choose_backend()  # the package's GL backend, before any baselines module imports mujoco
