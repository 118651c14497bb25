"""Exported policies: safetensors + JSON files that act in NumPy, without torch.

A policy file is ``NAME.safetensors`` (the tensors) plus ``NAME.json`` (same stem, the
metadata; a copy sits in the safetensors header under ``humanoid-football-policy``)::

    {"format": "humanoid-football-policy", "version": 1,
     "architecture": {"type": "mpo_gaussian", ...network sizes, observation layout...},
     "observation_keys": [...], "action_size": 60, "walker": "humanoid",
     "walker_version": "2020", "action_space": "npmp_latent" | "joints",
     "action_low": [...] | null, "action_high": [...] | null,
     "tensors": {name: shape}, ...extra keys (e.g. "drill", "decoder_sha256")}

``export_policy(path, agent, ...)`` writes one from an MPO agent (its policy network with the
observation encoders, football attention torso and LSTM; ``baselines.mpo``; needs torch).
``load_policy(path) -> NumpyPolicy`` reads one with ``safetensors.numpy`` only: a crafted file
cannot run code (no pickle), and loading checks every tensor's name, shape and finiteness
against the metadata, with errors naming the file and the tensor.

The policy protocol
-------------------
Analysis tools, evaluators and the main command program against :class:`Policy`, the one
protocol an agent implements to be played, evaluated and analysed (the paper's agents are of
this form, appendix "Agent Architecture"):

* a policy is a function from the observation history ``h_t = (o_1, ..., o_t)`` to an action
  distribution ``pi(. | h_t)``; the history is carried as a recurrent state (a tuple of
  arrays), so ``distribution(observation, state) -> (ActionDistribution, next_state)`` with
  ``initial_state(batch_size=1)`` for ``h_0`` (feed-forward policies use the empty state
  ``()``); ``observation`` is one observation or a batch with a leading axis ``[B, ...]``
  (then the state is one of batch ``B``);
* :class:`ActionDistribution` is a diagonal Gaussian (``mean``, ``std``, ``sample(rng)``,
  ``log_prob(action)``) in the policy's own action space: the NPMP latent for
  ``"npmp_latent"`` policies, the pre-clipping joint space for ``"joints"`` ones;
  ``to_env(action)`` maps it to what the environment takes (clipped and rescaled into
  bounded boxes, unchanged for latents).

Optional members, which the analyses (``baselines.analysis``, ``docs/knowledge.md``) use
where a policy has them and do without (saying so) where it has not:

* ``channels`` (reward-channel names) with ``values(observation, state) -> {channel:
  value}``: per-channel value estimates after ``observation`` (arrays ``(B,)`` for a batch),
  and ``channel_weights`` (the ``alpha_l`` of each channel). Exported MPO policies carry no
  critic and have neither; a Stage 3 agent loaded with its critic has both;
* ``representation(observation, state) -> (B, D)``: the internal state the knowledge
  probes read after ``observation`` (an LSTM's ``(h, c)``; a feed-forward network's torso
  output). Without it a recurrent policy's next state, concatenated, stands in.

:class:`NumpyPolicy` adds the stateful convenience API: ``policy(observation) -> action``
(the deterministic mean by default, ``sample=True`` draws from a seeded generator) and
``reset()`` at episode starts.
"""

from __future__ import annotations

from typing import Any

from baselines.policy.numpy_policy import (
    POLICY_FORMAT,
    POLICY_VERSION,
    ActionDistribution,
    NumpyPolicy,
    Policy,
    load_policy,
    policy_paths,
)


def __getattr__(name: str) -> Any:
    """``export_policy`` is imported on first use: it needs torch, loading does not."""
    if name == "export_policy":
        from baselines.policy.export import export_policy

        return export_policy
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["POLICY_FORMAT", "POLICY_VERSION", "ActionDistribution", "NumpyPolicy", "Policy",
           "export_policy", "load_policy", "policy_paths"]
