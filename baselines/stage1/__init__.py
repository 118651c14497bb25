"""Stage 1 of the paper (Section 3.2): mocap -> tracking experts -> rollouts -> NPMP.

``python -m baselines.stage1 {convert,track,rollout,distill,evaluate,all}``; see docs/stage1.md.
"""

from baselines.stage1.config import Stage1Config, paper, tiny
from baselines.stage1.rewards import COMIC_MAX, comic_reward, termination_error
from baselines.stage1.tracking_env import FlatObservation, ResidualAction, TrackingEnv, expert_env

__all__ = ["COMIC_MAX", "FlatObservation", "ResidualAction", "Stage1Config", "TrackingEnv",
           "comic_reward", "expert_env", "paper", "termination_error", "tiny"]
