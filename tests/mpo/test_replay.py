"""Sequence adder (windows, padding, final observation, stored state) and replay."""

from __future__ import annotations

import numpy as np

from baselines.mpo.replay import SequenceAdder, SequenceReplay


def _run_episode(adder: SequenceAdder, n: int) -> list[dict[str, np.ndarray]]:
    out = []
    for t in range(n):
        state = [np.full(3, float(t)), np.full(3, -float(t))]
        out += adder.add({"x": np.array([t, 0.0])}, state, np.array([t]), -t, np.array([t, 2 * t]),
                         1.0)
    out += adder.end_episode({"x": np.array([n, 0.0])}, [np.zeros(3), np.zeros(3)])
    return out


def test_adder_windows_cover_every_transition_and_pad() -> None:
    adder = SequenceAdder(length=4, period=3)
    seqs = _run_episode(adder, 7)  # steps 0..6 plus final obs 7
    starts = [int(s["obs/x"][0, 0]) for s in seqs]
    assert starts == [0, 3, 6]
    last = seqs[-1]
    np.testing.assert_array_equal(last["obs/x"][:, 0], [6, 7, 0, 0])  # Final obs, then padding.
    np.testing.assert_array_equal(last["valid"], [1, 0, 0, 0])
    np.testing.assert_array_equal(last["reward"][0], [6, 12])
    np.testing.assert_array_equal(seqs[1]["state_0"], np.full(3, 3.0))  # State at window start.
    np.testing.assert_array_equal(seqs[1]["state_1"], np.full(3, -3.0))
    trained = {int(s["obs/x"][t, 0]) for s in seqs for t in range(3) if s["valid"][t]}
    assert trained == set(range(7))


def test_replay_ring_and_state_dict_roundtrip() -> None:
    replay = SequenceReplay(capacity=3)
    for i in range(5):
        replay.add({"obs": np.full((2, 1), i, np.float32)})
    assert len(replay) == 3
    batch = replay.sample(50, np.random.default_rng(0))
    assert set(np.unique(batch["obs"])) == {2.0, 3.0, 4.0}
    other = SequenceReplay(capacity=1)
    other.load_state_dict(replay.state_dict())
    a = replay.sample(10, np.random.default_rng(1))
    b = other.sample(10, np.random.default_rng(1))
    np.testing.assert_array_equal(a["obs"], b["obs"])
    other.add({"obs": np.full((2, 1), 9, np.float32)})
    replay.add({"obs": np.full((2, 1), 9, np.float32)})
    np.testing.assert_array_equal(replay.state_dict()["data"]["obs"],
                                  other.state_dict()["data"]["obs"])
