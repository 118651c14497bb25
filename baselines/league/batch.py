"""Several training matches at once: one ``football_env.vector.FootballSelfPlayVectorEnv``
(the matches' physics on native threads) and one batched actor call per agent and step.

Match k is played between agents ``pairs[k] = (home, away)`` (indices into ``actors``); every
agent acts for all of its players in all matches in one forward pass, one recurrent state
row and one replay adder per (match, player) (each player acts on its own observation: the
agent cloned into its team, independent execution as in :func:`baselines.league.match.
play_match`). An entry of ``actors`` may instead be a fixed opponent (a
:class:`~baselines.league.match.CallableTeam`, e.g. a scripted bot): one policy per
(match, player) from its factory, acting on that player's observation, nothing recorded.
Matches reset with seeds ``seeds[k]``, so match k's kick-off is that of
``parallel_env().reset(seed=seeds[k])``.

All matches of a batch share the time limit and so end together; one that ends earlier (a
physics blow-up) is recorded up to its end and its restarted episode is ignored until the
others finish.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from baselines.league.match import CallableTeam, match_result
from baselines.mpo.actor import Actor
from baselines.mpo.config import ENV_REWARD, MPOConfig
from baselines.mpo.networks import map_obs
from baselines.mpo.replay import SequenceAdder
from baselines.mpo.train import extract_rewards
from football_env.rewards import channel_key


@dataclass
class MatchReport:
    """A training match: home result, score, control steps, and per side the replay
    sequences, env steps (players x steps) and mean per-channel returns."""

    result: int
    score: tuple[int, int]
    steps: int
    sequences: tuple[list[dict[str, np.ndarray]], list[dict[str, np.ndarray]]]
    env_steps: tuple[int, int]
    channel_returns: tuple[list[float], list[float]] = field(default=([], []))


class _RowSet:
    """(match, player) rows of a (num_envs, num_agents, ...) batch."""

    def __init__(self, matches: np.ndarray, players: np.ndarray) -> None:
        self.matches, self.players = matches, players

    def take(self, batch: Any) -> Any:
        """These rows of a (num_envs, num_agents, ...) array or dict of them."""
        return map_obs(batch, lambda x: x[self.matches, self.players])


class _Rows(_RowSet):
    """The (match, player) rows one agent acts for."""

    def __init__(self, actor: Actor, config: MPOConfig, matches: np.ndarray,
                 players: np.ndarray, sides: np.ndarray) -> None:
        super().__init__(matches, players)
        self.actor, self.config, self.sides = actor, config, sides
        self.state = actor.initial_state(len(matches))
        self.adders = [SequenceAdder(config.stored_length, config.sequence_period)
                       for _ in matches]
        self.returns = np.zeros((len(matches), config.num_channels))
        self.keys = tuple(channel_key(c.name) for c in config.channels if c.name != ENV_REWARD)


class _FixedRows(_RowSet):
    """The (match, player) rows a fixed opponent acts for: one policy per row, no replay."""

    def __init__(self, team: CallableTeam, matches: np.ndarray, players: np.ndarray) -> None:
        super().__init__(matches, players)
        self.policies = [team.new_policy() for _ in matches]

    def act(self, batch: Any) -> np.ndarray:
        obs = self.take(batch)
        return np.stack([np.asarray(policy(map_obs(obs, itemgetter(j))), np.float32)
                         for j, policy in enumerate(self.policies)])


def _proprio(decoder: Any, obs: dict[str, np.ndarray]) -> np.ndarray:
    """Decoder inputs (num_envs * num_agents, P) from (num_envs, num_agents, ...) arrays."""
    return np.concatenate([v.reshape(v.shape[0] * v.shape[1], -1)
                           for v in (obs[k] for k in decoder.proprio_keys)], axis=-1)


def play_training_matches(envs: Any, actors: Sequence[Actor | CallableTeam],
                          configs: Sequence[MPOConfig | None],
                          pairs: Sequence[tuple[int, int]], seeds: Sequence[int],
                          decoder: Any = None, deterministic: bool = False
                          ) -> list[MatchReport]:
    """Plays ``len(pairs)`` recorded matches in ``envs`` (a ``FootballSelfPlayVectorEnv`` of
    that many matches, autoreset disabled); ``decoder`` (an ``NPMPDecoder``) maps the
    agents' latent actions to joint controls. Fixed opponents (``CallableTeam`` entries of
    ``actors``, config None) act in the env's own action space, so not with a decoder; their
    side of a report has no sequences and no channel returns."""
    n, num_agents = envs.num_envs, envs.num_agents
    if len(pairs) != n or len(seeds) != n:
        raise ValueError(f"{n} matches in the vector env, got {len(pairs)} pairs and "
                         f"{len(seeds)} seeds")
    if AutoresetMode(envs.autoreset_mode) != AutoresetMode.DISABLED:
        raise ValueError("play_training_matches needs a vector env with autoreset disabled")
    team_size = num_agents // 2
    groups, fixed = [], []
    for g, (actor, config) in enumerate(zip(actors, configs, strict=True)):
        rows = [(k, p, int(p >= team_size)) for k, pair in enumerate(pairs)
                for p in range(num_agents) if pair[int(p >= team_size)] == g]
        if not rows:
            continue
        m, p, s = (np.asarray(c) for c in zip(*rows))
        if isinstance(actor, CallableTeam):
            if decoder is not None:
                raise ValueError("fixed opponents act in the env's action space; they cannot "
                                 "play through an NPMP decoder")
            fixed.append(_FixedRows(actor, m, p))
        else:
            groups.append(_Rows(actor, config, m, p, s))
    if not groups:
        raise ValueError("play_training_matches needs a learning agent in at least one match")
    obs, _ = envs.reset(seed=[int(s) for s in seeds])
    sinks: list[tuple[list, list]] = [([], []) for _ in range(n)]
    active, steps = np.ones(n, bool), np.zeros(n, int)
    outcomes: list[tuple[int, tuple[int, int]] | None] = [None] * n
    while active.any():
        actions, acted = None, []
        for rows in groups:
            row_obs = rows.take(obs)
            out = rows.actor.act(row_obs, rows.state, deterministic=deterministic)
            if actions is None:
                actions = np.zeros((n, num_agents, out.env_action.shape[-1]), np.float32)
            actions[rows.matches, rows.players] = out.env_action
            acted.append((row_obs, out))
        for opponent in fixed:
            actions[opponent.matches, opponent.players] = opponent.act(obs)
        controls = actions if decoder is None else decoder(
            _proprio(decoder, obs),
            actions.reshape(n * num_agents, -1)).reshape(n, num_agents, -1)
        next_obs, reward, term, trunc, infos = envs.step(controls)
        done = np.logical_or(term, trunc)
        for rows, (row_obs, out) in zip(groups, acted):
            r = extract_rewards(rows.take(reward), {k: rows.take(infos[k]) for k in rows.keys},
                                rows.config.channels)
            final = rows.take(next_obs) if done.any() else None
            for j, k in enumerate(rows.matches):
                if not active[k]:
                    continue
                state_row = [s[j].numpy() for s in rows.state]
                seqs = rows.adders[j].add(map_obs(row_obs, itemgetter(j)), state_row, out.action[j],
                                          out.log_prob[j], r[j], 0.0 if term[k] else 1.0)
                if done[k]:
                    seqs += rows.adders[j].end_episode(map_obs(final, itemgetter(j)),
                                                       [s[j].numpy() for s in out.state])
                rows.returns[j] += r[j]
                sinks[k][rows.sides[j]].extend(seqs)
            rows.state = out.state
        steps[active] += 1
        for k in np.flatnonzero(done & active):
            info = {"match_result": infos["match_result"][k, 0], "score": infos["score"][k]}
            outcomes[k] = (match_result(info, 0), (int(info["score"][0]),
                                                   int(info["score"][1])))
            active[k] = False
        if done.any() and active.any():  # restart ended matches; ignored until the batch ends
            next_obs, _ = envs.reset(options={"reset_mask": done})
        obs = next_obs
    reports = []
    for k in range(n):
        returns: tuple[list[float], list[float]] = ([], [])
        for side in (0, 1):
            per_player = np.concatenate([rows.returns[(rows.matches == k) & (rows.sides == side)]
                                         for rows in groups])
            if len(per_player):
                returns[side].extend(per_player.mean(0).tolist())
        result, score = outcomes[k]
        reports.append(MatchReport(result, score, int(steps[k]), sinks[k],
                                   (team_size * int(steps[k]),) * 2, returns))
    return reports
