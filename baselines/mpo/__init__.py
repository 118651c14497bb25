"""Multi-channel MPO with Retrace, recurrent/attention networks and prior-KL regularisation.

Reference: Liu et al., "From Motor Control to Team Play in Simulated Humanoid Football",
appendix "Policy Optimization with MPO" and "Agent Architecture"; Abdolmaleki et al. (2018).
"""

from baselines.common.extras import lazy_exports

# imported on first use: the submodules need torch (the train extra)
__getattr__, __dir__ = lazy_exports(__name__, {
    "ActionScaler": "actor",
    "Actor": "actor",
    "ActorOutput": "actor",
    "ENV_REWARD": "config",
    "MPOConfig": "config",
    "ObservationSpec": "config",
    "RewardChannel": "config",
    "Learner": "learner",
    "CriticNetwork": "networks",
    "ObservationEncoder": "networks",
    "PolicyNetwork": "networks",
    "PriorPolicy": "priors",
    "SequenceAdder": "replay",
    "SequenceReplay": "replay",
    "Trainer": "train",
    "extract_rewards": "train",
    "updates_due": "train",
})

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
