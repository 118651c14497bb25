"""R2D2's stored state: the recurrent state carried across replay sequences (issue 31).

The actor unrolls the policy and the critic's torso on what it observes; every replay
sequence stores both states as they were at its first step, and the learner starts its
unrolls (burn-in first) from them instead of from zeros.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from baselines.mpo import Learner, Trainer
from baselines.mpo.actor import Actor
from baselines.mpo.networks import map_obs
from baselines.mpo.presets import smoke_config
from baselines.mpo.replay import SequenceAdder
from baselines.mpo.toy_envs import PointMassEnv


def _config(**kw):
    return smoke_config(use_lstm=True, lstm_size=8, sequence_length=4, sequence_period=2,
                        burn_in=2, **kw)


def test_sequences_store_the_policy_and_critic_state_of_their_first_step():
    torch.manual_seed(0)
    cfg = _config()
    env = PointMassEnv()
    learner = Learner(env.observation_space, env.action_space, cfg)
    actor = Actor(env.observation_space, env.action_space, cfg, seed=0)
    actor.load_policy(learner.policy_state_dict())
    adder = SequenceAdder(cfg.stored_length, cfg.sequence_period)
    obs, _ = env.reset(seed=0)
    state, states, seen, sequences = actor.initial_state(1), [], [], []
    for _ in range(12):
        states.append([s[0].numpy().copy() for s in state])
        seen.append(obs)
        out = actor.act(obs[None], state)
        sequences += adder.add(obs, [s[0].numpy() for s in state], out.action[0],
                               float(out.log_prob[0]), np.zeros(1), 1.0)
        state = out.state
        obs, *_ = env.step(out.env_action[0])
    assert len(state) == 4  # policy (h, c), then the critic torso's (h, c)
    later = sequences[2]  # starts at step 4: its states are the ones carried there
    for i in range(4):
        np.testing.assert_array_equal(later[f"state_{i}"], states[4][i])
    assert np.abs(later["state_2"]).sum() > 0  # the critic's state is not reset per sequence

    # The stored critic state is the critic torso's own unroll over o_0 .. o_3.
    first = torch.as_tensor(np.stack(seen[:4])[:, None])
    with torch.no_grad():
        _, (h, c) = learner.critic.embed(first, learner.critic.initial_state(1))
    np.testing.assert_allclose(later["state_2"], h[0].numpy(), atol=1e-6)
    np.testing.assert_allclose(later["state_3"], c[0].numpy(), atol=1e-6)


def test_the_learner_starts_the_critic_from_the_stored_state():
    """The same batch with the critic's stored state zeroed gives another critic loss."""
    torch.manual_seed(0)
    cfg = _config()
    trainer = Trainer(lambda: PointMassEnv(), cfg)
    trainer.train(200, progress=False)
    batch = trainer.replay.sample(8, np.random.default_rng(0))
    assert {"state_2", "state_3"} <= set(batch)
    zeroed = dict(batch, state_2=np.zeros_like(batch["state_2"]),
                  state_3=np.zeros_like(batch["state_3"]))
    losses = []
    for b in (batch, zeroed):
        torch.manual_seed(1)
        learner = Learner(trainer.envs.single_observation_space,
                          trainer.envs.single_action_space, cfg)
        learner.load_state_dict(trainer.learner.state_dict())
        losses.append(learner.step(b)["critic_loss"])
    assert losses[0] != pytest.approx(losses[1], rel=1e-6)


def test_a_recurrent_actor_refuses_policy_only_weights():
    cfg = _config()
    env = PointMassEnv()
    learner = Learner(env.observation_space, env.action_space, cfg)
    actor = Actor(env.observation_space, env.action_space, cfg)
    with pytest.raises(ValueError, match="critic torso"):
        actor.load_policy({k: v for k, v in learner.policy_state_dict().items()
                           if not k.startswith("critic_torso.")})
    obs = map_obs(env.reset(seed=0)[0], lambda x: x[None])
    assert actor.act(obs, actor.initial_state(1)).mean.shape == (1, 2)
