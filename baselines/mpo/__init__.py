"""Multi-channel MPO with Retrace, recurrent/attention networks and prior-KL regularisation.

Reference: Liu et al., "From Motor Control to Team Play in Simulated Humanoid Football",
appendix "Policy Optimization with MPO" and "Agent Architecture"; Abdolmaleki et al. (2018).
"""

from baselines.mpo.actor import ActionScaler, Actor, ActorOutput
from baselines.mpo.config import ENV_REWARD, MPOConfig, ObservationSpec, RewardChannel
from baselines.mpo.learner import Learner
from baselines.mpo.networks import CriticNetwork, ObservationEncoder, PolicyNetwork
from baselines.mpo.priors import PriorPolicy
from baselines.mpo.replay import SequenceAdder, SequenceReplay
from baselines.mpo.train import Trainer, extract_rewards, updates_due

__all__ = [
    "ENV_REWARD",
    "ActionScaler",
    "Actor",
    "ActorOutput",
    "CriticNetwork",
    "Learner",
    "MPOConfig",
    "ObservationEncoder",
    "ObservationSpec",
    "PolicyNetwork",
    "PriorPolicy",
    "RewardChannel",
    "SequenceAdder",
    "SequenceReplay",
    "Trainer",
    "extract_rewards",
    "updates_due",
]
