"""The fast learner computes the same update as the straightforward one (issue 30).

Reference: the critic head evaluated on ``concat([embedding, action])`` per sampled action,
and foreach (not fused) Adam.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from torch import nn

from baselines.mpo import Learner, ObservationSpec, RewardChannel
from baselines.mpo.networks import CriticNetwork
from baselines.mpo.presets import smoke_config
from baselines.mpo.toy_envs import PointMassEnv

CHANNELS = (RewardChannel("closeness", alpha=1.0, gamma=0.9),
            RewardChannel("effort", alpha=0.5, gamma=0.5))


def _concat_q(critic: CriticNetwork, embedding: torch.Tensor,
              action: torch.Tensor) -> torch.Tensor:
    """What ``CriticNetwork.q`` computes, written out: head(concat(e, a)) per action."""
    emb = embedding.expand(*action.shape[:-1], embedding.shape[-1])
    if critic.bounded:
        action = action.clamp(-1.0, 1.0)
    return critic.out(critic.head(torch.cat([emb, action], dim=-1)))


@pytest.mark.parametrize("bounded", [True, False])
def test_critic_q_equals_the_concatenated_head(bounded: bool) -> None:
    env = PointMassEnv()
    torch.manual_seed(0)
    critic = CriticNetwork(env.observation_space, 2, smoke_config(channels=CHANNELS),
                           bounded=bounded)
    emb = torch.randn(6, 4, critic.torso.out_dim)
    actions = 3.0 * torch.randn(7, 6, 4, 2)  # Sample axis first, some outside [-1, 1].
    fast = critic.q(emb, actions)
    assert fast.shape == (7, 6, 4, 2)
    torch.testing.assert_close(fast, _concat_q(critic, emb, actions), rtol=1e-5, atol=1e-6)
    torch.testing.assert_close(critic.q(emb, actions[0]), _concat_q(critic, emb, actions[0]),
                               rtol=1e-5, atol=1e-6)


def _batch(cfg, rng: np.random.Generator, dict_obs: bool) -> dict[str, np.ndarray]:
    b, length = cfg.batch_size, cfg.stored_length
    batch = {"action": rng.normal(size=(b, length, 2)).astype(np.float32),
             "log_prob": rng.normal(-2.0, 0.3, size=(b, length)).astype(np.float32),
             "reward": rng.normal(size=(b, length, 2)).astype(np.float32),
             "discount": (rng.random((b, length)) > 0.1).astype(np.float32),
             "valid": np.ones((b, length), np.float32)}
    batch["valid"][0, -3:] = 0.0  # An episode end inside the sequence.
    if dict_obs:
        for key in ("position", "goal"):
            batch[f"obs/{key}"] = rng.normal(size=(b, length, 2)).astype(np.float32)
    else:
        batch["obs"] = rng.normal(size=(b, length, 4)).astype(np.float32)
    if cfg.use_lstm:
        batch["state_0"] = rng.normal(size=(b, cfg.lstm_size)).astype(np.float32)
        batch["state_1"] = rng.normal(size=(b, cfg.lstm_size)).astype(np.float32)
    return batch


def _reference(learner: Learner) -> Learner:
    """The same learner with the concatenating critic head and foreach Adam."""
    for critic in (learner.critic, learner.target_critic):
        critic.q = lambda e, a, c=critic: _concat_q(c, e, a)
    for name, module in (("policy_opt", learner.policy), ("critic_opt", learner.critic),
                         ("dual_opt", learner.duals)):
        lr = getattr(learner, name).param_groups[0]["lr"]
        setattr(learner, name, torch.optim.Adam(module.parameters(), lr=lr, foreach=True))
    return learner


@pytest.mark.parametrize("lstm,dict_obs", [(False, False), (True, True)])
def test_learner_updates_equal_the_reference_updates(lstm: bool, dict_obs: bool) -> None:
    """Seeded: 8 updates of the fast learner and of the reference give the same networks."""
    torch.set_num_threads(1)
    env = PointMassEnv(dict_obs=dict_obs)
    spec = ObservationSpec(proprio=("position",), context=("goal",)) if dict_obs else \
        ObservationSpec()
    cfg = smoke_config(channels=CHANNELS, use_lstm=lstm, burn_in=2 if lstm else 0,
                       batch_size=8, target_update_period=3, observation_spec=spec)
    learners = []
    for make_reference in (False, True):
        torch.manual_seed(0)
        learner = Learner(env.observation_space, env.action_space, cfg)
        if make_reference:
            learner = _reference(learner)
        rng = np.random.default_rng(1)
        torch.manual_seed(1)
        stats = [learner.step(_batch(cfg, rng, dict_obs)) for _ in range(8)]
        learners.append((learner, stats))
    (fast, fast_stats), (ref, ref_stats) = learners
    for a, b in zip(fast_stats, ref_stats, strict=True):
        assert a.keys() == b.keys()
        np.testing.assert_allclose([a[k] for k in a], [b[k] for k in a], rtol=1e-4, atol=1e-5)
    for net in ("policy", "critic", "target_policy", "target_critic", "duals"):
        fast_net: nn.Module = getattr(fast, net)
        ref_params = dict(getattr(ref, net).named_parameters())
        for name, p in fast_net.named_parameters():
            torch.testing.assert_close(p, ref_params[name], rtol=1e-4, atol=1e-5,
                                       msg=f"{net}.{name}")


def test_retrace_gets_the_target_q_of_the_replayed_actions(monkeypatch) -> None:
    """The batched critic call splits back into Q(x_t, a_t) of the replay and the samples."""
    import baselines.mpo.learner as learner_module

    env = PointMassEnv()
    cfg = smoke_config(channels=CHANNELS, batch_size=4)
    torch.manual_seed(0)
    learner = Learner(env.observation_space, env.action_space, cfg)
    seen, retrace = {}, learner_module.retrace_targets

    def spy(rewards, discounts, gammas, q_taken, values, *rest):
        seen.update(q_taken=q_taken, values=values)
        return retrace(rewards, discounts, gammas, q_taken, values, *rest)

    monkeypatch.setattr(learner_module, "retrace_targets", spy)
    batch = _batch(cfg, np.random.default_rng(0), dict_obs=False)
    with torch.no_grad():
        obs = torch.as_tensor(batch["obs"]).transpose(0, 1)
        emb, _ = learner.target_critic.embed(obs, ())
        expected = _concat_q(learner.target_critic, emb,
                             torch.as_tensor(batch["action"]).transpose(0, 1))
    learner.step(batch)
    torch.testing.assert_close(seen["q_taken"], expected, rtol=1e-5, atol=1e-6)
    assert seen["values"].shape == expected.shape
    assert not torch.allclose(seen["values"], expected)  # E_pi Q, not the replayed actions.
