"""Exporting an MPO agent's policy network to the policy file format (``baselines.policy``)."""

from __future__ import annotations

import dataclasses
import functools
import json
from collections.abc import Mapping
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from baselines.common.files import atomic_path, jsonable
from baselines.policy.numpy_policy import (
    CRITIC_PREFIX,
    POLICY_FORMAT,
    POLICY_VERSION,
    policy_paths,
)


@functools.cache
def _code_version() -> str:
    from baselines.common.provenance import code_version

    return code_version()


def _policy_network(agent: Any):
    """The ``PolicyNetwork`` of a Trainer, Learner, Actor or the network itself."""
    from baselines.mpo.networks import PolicyNetwork

    for net in (agent, getattr(agent, "policy", None),
                getattr(getattr(agent, "learner", None), "policy", None)):
        if isinstance(net, PolicyNetwork):
            return net
    raise TypeError(f"cannot find an MPO PolicyNetwork in {type(agent).__name__} (pass a "
                    "Trainer, Learner, Actor or PolicyNetwork)")


def _critic_network(agent: Any) -> Any:
    """The ``CriticNetwork`` of a Trainer / Learner (or the network itself), else None."""
    from baselines.mpo.networks import CriticNetwork

    for net in (agent, getattr(agent, "critic", None),
                getattr(getattr(agent, "learner", None), "critic", None)):
        if isinstance(net, CriticNetwork):
            return net
    return None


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
    decoder: str | Path | Mapping[str, Any] | None = None,
    critic: Any = None,
    provenance: Mapping[str, Any] | None = None,
    metadata: Mapping[str, Any] | None = None,
) -> Path:
    """Writes ``NAME.safetensors`` + ``NAME.json`` for ``agent``'s policy; returns the weights.

    The file describes itself (``docs/policies.md``): weights, architecture, observation keys
    and layout, action space, recurrent state shape, the decoder a latent policy acts
    through (name and sha256), the multi-channel critic when one is given, provenance.

    Args:
      path: ``NAME``, ``NAME.safetensors`` or ``NAME.json``.
      agent: a ``baselines.mpo`` Trainer, Learner, Actor or PolicyNetwork (its online policy).
      action_space: the env's Box. Bounded boxes store their bounds (the NumPy policy clips and
        rescales into them, as ``baselines.mpo.Actor`` does); unbounded ones (an NPMP latent)
        store none. Defaults to ``agent.envs.single_action_space`` for a Trainer.
      walker, walker_version: the body the policy controls (contract 4).
      action_space_kind: ``"joints"`` or ``"npmp_latent"``; default from the bounds.
      decoder: the NPMP decoder file a latent policy acts through (or its
        ``baselines.policy.decoders.decoder_reference``); without one a latent policy's file
        names no decoder and acts only on envs that take latents.
      critic: a ``CriticNetwork`` to store with the policy (per-channel values for the
        analyses), or ``True`` for ``agent``'s own (a Trainer's / Learner's); default none.
      provenance: what made the file (run, agent, env steps...); the code version and the
        UTC time are added.
      metadata: extra JSON-serialisable keys (e.g. ``drill``, ``role``).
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
    reference = None
    if decoder is not None:
        from baselines.policy.decoders import decoder_reference

        reference = dict(decoder) if isinstance(decoder, Mapping) else decoder_reference(decoder)
        if int(reference["latent_size"]) != int(np.prod(action_space.shape)):
            raise ValueError(f"decoder latent size {reference['latent_size']} is not the "
                             f"action size {int(np.prod(action_space.shape))}")
    critic_net = _critic_network(agent) if critic is True else critic
    with torch.no_grad():
        tensors = {k: v.detach().cpu().float().contiguous().numpy()
                   for k, v in net.state_dict().items()}
        critic_tensors = {} if critic_net is None else {
            k: v.detach().cpu().float().contiguous().numpy()
            for k, v in critic_net.state_dict().items()}
    arch = architecture(net)
    channels = net.config.channels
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
        # Per-player state arrays (h, c) of an LSTM policy; [] for a feed-forward one.
        "recurrent_state": [[int(net.config.lstm_size)]] * 2 if net.config.use_lstm else [],
        "decoder": reference,
        "critic": None if critic_net is None else {
            "type": "mpo_multichannel_q", "channels": [c.name for c in channels],
            "channel_weights": [float(c.alpha) for c in channels],
            "discounts": [float(c.gamma) for c in channels]},
        "provenance": {**jsonable(dict(provenance or {})), "code_version": _code_version(),
                       "created": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")},
        "mpo_config": jsonable(dataclasses.asdict(net.config)),
        "tensors": {k: list(v.shape) for k, v in tensors.items()},
        "critic_tensors": {k: list(v.shape) for k, v in critic_tensors.items()},
    }
    for key, value in (metadata or {}).items():
        if key in meta:
            raise ValueError(f"metadata key {key!r} is reserved by the policy format")
        meta[key] = value
    weights, json_path = policy_paths(path)
    if reference is not None:
        from baselines.policy.decoders import relative_reference

        meta["decoder"] = relative_reference(reference, json_path)
    text = json.dumps(meta, indent=1)
    tensors.update({CRITIC_PREFIX + k: v for k, v in critic_tensors.items()})
    with atomic_path(weights) as tmp:
        save_file(tensors, str(tmp), metadata={POLICY_FORMAT: text})
    with atomic_path(json_path) as tmp:
        tmp.write_text(text)
    return weights
