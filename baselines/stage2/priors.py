"""Drill prior files and their loader for Stage 3.

A drill prior is an exported policy (``baselines.policy`` format: ``<drill>.safetensors`` +
``<drill>.json``) with the extra metadata ``role = "drill_prior"``, ``drill``,
``observation_keys`` (the reduced observation, ``drills.prior_observation_keys``),
``decoder_sha256`` (of the Stage 1 decoder file whose latent space it lives in; null for
BoxHead raw actions), ``distillation_loss`` and ``expert_fitness``.

``load_prior(path)`` rebuilds it as a torch module that satisfies
``baselines.mpo.priors.PriorPolicy``: it maps a time-major football (or drill) observation
dict ``[T, B, ...]`` to ``(mean, std)`` ``[T, B, A]``, reading only its own keys, so Stage 3
passes the list of four to ``baselines.mpo.Learner(priors=...)``. ``load_policy`` (NumPy)
reads the same files for analysis.
"""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from baselines.common.files import file_sha256
from baselines.mpo.config import MPOConfig
from baselines.mpo.networks import PolicyNetwork
from baselines.policy import load_policy, policy_paths

ROLE = "drill_prior"


class DrillPrior(nn.Module):
    """A frozen drill prior mu_k(. | o~_t): ``prior(observations) -> (mean, std)``."""

    def __init__(self, network: PolicyNetwork, metadata: dict) -> None:
        super().__init__()
        self.network = network.requires_grad_(False).eval()
        self.metadata = metadata
        self.drill = str(metadata["drill"])
        self.observation_keys = tuple(metadata["observation_keys"])

    @torch.no_grad()
    def forward(self, observations: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        missing = [k for k in self.observation_keys if k not in observations]
        if missing:
            raise KeyError(f"drill prior {self.drill!r} needs observation keys {missing}")
        obs = {k: observations[k] for k in self.observation_keys}
        lead = next(iter(obs.values())).shape[:2]
        mean, std, _ = self.network(obs, self.network.initial_state(lead[1]))
        return mean, std


def load_prior(path: str | Path, decoder: str | Path | None = None) -> DrillPrior:
    """Loads ``priors/<drill>.safetensors`` (validated like any policy file).

    With ``decoder`` (the Stage 1 decoder file Stage 3 acts through) the prior's recorded
    ``decoder_sha256`` must match, since a prior in another latent space is meaningless.
    """
    from safetensors.torch import load_file

    policy = load_policy(path)  # Validates names, shapes, finiteness, and the forward pass.
    meta = policy.metadata
    weights, _ = policy_paths(path)
    if meta.get("role") != ROLE:
        raise ValueError(f"{weights}: role {meta.get('role')!r}, expected {ROLE!r}")
    if decoder is not None:
        digest = file_sha256(decoder)
        if meta.get("decoder_sha256") != digest:
            raise ValueError(f"{weights}: distilled through decoder sha256 "
                             f"{meta.get('decoder_sha256')}, but {decoder} has {digest}")
    arch = meta["architecture"]
    space = gym.spaces.Dict({k: gym.spaces.Box(-np.inf, np.inf, tuple(s), np.float32)
                             for k, s in arch["observation_shapes"].items()})
    cfg = MPOConfig.from_dict(meta["mpo_config"])
    network = PolicyNetwork(space, int(meta["action_size"]), cfg,
                            bounded=meta["action_space"] == "joints")
    network.load_state_dict(load_file(str(weights)))
    network._std_scale = float(arch["std_scale"])
    return DrillPrior(network, meta)


def prior_path(workdir: str | Path, drill: str) -> Path:
    return Path(workdir) / "priors" / f"{drill}.safetensors"


def read_prior_metadata(path: str | Path) -> dict:
    return json.loads(policy_paths(path)[1].read_text())
