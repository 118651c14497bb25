"""Exporting an MPO agent's policy network to the policy file format (``baselines.policy``)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from baselines.common.files import atomic_path, jsonable
from baselines.policy.numpy_policy import POLICY_FORMAT, POLICY_VERSION, policy_paths


def _policy_network(agent: Any):
    """The ``PolicyNetwork`` of a Trainer, Learner, Actor or the network itself."""
    from baselines.mpo.networks import PolicyNetwork

    for net in (agent, getattr(agent, "policy", None),
                getattr(getattr(agent, "learner", None), "policy", None)):
        if isinstance(net, PolicyNetwork):
            return net
    raise TypeError(f"cannot find an MPO PolicyNetwork in {type(agent).__name__} (pass a "
                    "Trainer, Learner, Actor or PolicyNetwork)")


def architecture(net: Any) -> dict[str, Any]:
    """JSON description of a ``PolicyNetwork``: what the NumPy forward pass needs."""
    cfg = net.config
    encoder = net.torso.encoder
    arch: dict[str, Any] = {
        "type": "mpo_gaussian",
        "encoder_sizes": list(cfg.encoder_sizes),
        "player_encoder_sizes": list(cfg.player_encoder_sizes),
        "attention_heads": int(cfg.attention_heads),
        "attention_dim": int(cfg.attention_dim),
        "use_lstm": bool(cfg.use_lstm),
        "lstm_size": int(cfg.lstm_size),
        "policy_head_sizes": list(cfg.policy_head_sizes),
        "std_scale": float(net._std_scale),
        "min_stddev": float(net._min_std),
    }
    if encoder.is_dict:
        spec = encoder.spec
        arch["observation"] = "dict"
        arch["observation_spec"] = {
            "proprio": list(spec.proprio), "context": list(spec.context),
            "teammates": spec.teammates, "opponents": spec.opponents,
        }
        used = [*spec.proprio, *spec.context, *(k for k in (spec.teammates, spec.opponents) if k)]
        arch["observation_shapes"] = {k: list(encoder.shapes[k]) for k in used}
    else:
        arch["observation"] = "box"
        arch["observation_spec"] = None
        arch["observation_shapes"] = {"observation": list(encoder.box_shape)}
    return arch


def export_policy(
    path: str | Path,
    agent: Any,
    action_space: Any = None,
    *,
    walker: str = "humanoid",
    walker_version: str = "2019",
    action_space_kind: str | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> Path:
    """Writes ``NAME.safetensors`` + ``NAME.json`` for ``agent``'s policy; returns the weights.

    Args:
      path: ``NAME``, ``NAME.safetensors`` or ``NAME.json``.
      agent: a ``baselines.mpo`` Trainer, Learner, Actor or PolicyNetwork (its online policy).
      action_space: the env's Box. Bounded boxes store their bounds (the NumPy policy clips and
        rescales into them, as ``baselines.mpo.Actor`` does); unbounded ones (an NPMP latent)
        store none. Defaults to ``agent.envs.single_action_space`` for a Trainer.
      walker, walker_version: the body the policy controls (contract 4).
      action_space_kind: ``"joints"`` or ``"npmp_latent"``; default from the bounds.
      metadata: extra JSON-serialisable keys (e.g. ``drill``, ``decoder_sha256``).
    """
    import torch
    from safetensors.numpy import save_file

    from baselines.mpo.actor import is_bounded

    net = _policy_network(agent)
    if action_space is None:
        envs = getattr(agent, "envs", None)
        if envs is None:
            raise ValueError("pass action_space= (the env's Box)")
        action_space = envs.single_action_space
    bounded = is_bounded(action_space)
    kind = action_space_kind or ("joints" if bounded else "npmp_latent")
    if kind not in ("joints", "npmp_latent"):
        raise ValueError(f"action_space_kind must be 'joints' or 'npmp_latent', got {kind!r}")
    with torch.no_grad():
        tensors = {k: v.detach().cpu().float().contiguous().numpy()
                   for k, v in net.state_dict().items()}
    arch = architecture(net)
    meta: dict[str, Any] = {
        "format": POLICY_FORMAT,
        "version": POLICY_VERSION,
        "architecture": arch,
        "observation_keys": list(arch["observation_shapes"]) if arch["observation"] == "dict"
        else [],
        "action_size": int(np.prod(action_space.shape)),
        "walker": walker,
        "walker_version": str(walker_version),
        "action_space": kind,
        "action_low": action_space.low.astype(float).tolist() if bounded else None,
        "action_high": action_space.high.astype(float).tolist() if bounded else None,
        "mpo_config": jsonable(dataclasses.asdict(net.config)),
        "tensors": {k: list(v.shape) for k, v in tensors.items()},
    }
    for key, value in (metadata or {}).items():
        if key in meta:
            raise ValueError(f"metadata key {key!r} is reserved by the policy format")
        meta[key] = value
    text = json.dumps(meta, indent=1)
    weights, json_path = policy_paths(path)
    with atomic_path(weights) as tmp:
        save_file(tensors, str(tmp), metadata={POLICY_FORMAT: text})
    with atomic_path(json_path) as tmp:
        tmp.write_text(text)
    return weights
