"""Exported policies: NumPy equals torch (MLP, LSTM, football attention), safe loading."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from baselines.policy import ActionDistribution, NumpyPolicy, Policy, load_policy

torch = pytest.importorskip("torch")

from baselines.mpo import MPOConfig, ObservationSpec  # noqa: E402
from baselines.mpo.networks import PolicyNetwork  # noqa: E402
from baselines.policy import export_policy  # noqa: E402

BOX = gym.spaces.Box(-np.inf, np.inf, (6,), np.float32)
JOINTS = gym.spaces.Box(-np.ones(4, np.float32), 2 * np.ones(4, np.float32))
LATENT = gym.spaces.Box(-np.inf, np.inf, (5,), np.float32)


def _box(*shape: int) -> gym.spaces.Box:
    return gym.spaces.Box(-np.inf, np.inf, shape, np.float32)


FOOTBALL = gym.spaces.Dict({
    "joints_pos": _box(7), "body_height": _box(1), "ball_ego_position": _box(3),
    "corners": _box(4, 2), "teammates": _box(1, 5), "opponents": _box(2, 5), "unused": _box(3),
})
FOOTBALL_SPEC = ObservationSpec(proprio=("joints_pos", "body_height"),
                                context=("ball_ego_position", "corners"),
                                teammates="teammates", opponents="opponents")
SMALL = dict(encoder_sizes=(16, 12), player_encoder_sizes=(8, 8), attention_heads=3,
             attention_dim=4, lstm_size=10, policy_head_sizes=(12, 9))


def _net(space: gym.Space, action_space: gym.spaces.Box, **kw) -> PolicyNetwork:
    torch.manual_seed(0)
    net = PolicyNetwork(space, int(action_space.shape[0]), MPOConfig(**{**SMALL, **kw}),
                        bounded=bool(np.isfinite(action_space.low).all()))
    with torch.no_grad():  # Move off the near-zero mean init so outputs are informative.
        for p in net.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return net


def _observations(space: gym.Space, steps: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    if isinstance(space, gym.spaces.Dict):
        return [{k: rng.standard_normal(s.shape).astype(np.float32) for k, s in space.items()}
                for _ in range(steps)]
    return [rng.standard_normal(space.shape).astype(np.float32) for _ in range(steps)]


def _torch_unroll(net: PolicyNetwork, observations) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(observations[0], dict):
        obs = {k: torch.as_tensor(np.stack([o[k] for o in observations]))[:, None]
               for k in observations[0]}
    else:
        obs = torch.as_tensor(np.stack(observations))[:, None]
    with torch.no_grad():
        mean, std, _ = net(obs, net.initial_state(1))
    return mean[:, 0].numpy(), std[:, 0].numpy()


CASES = {
    "mlp": (BOX, JOINTS, dict(use_lstm=False)),
    "lstm": (BOX, LATENT, dict(use_lstm=True)),
    "football_attention_lstm": (FOOTBALL, LATENT, dict(use_lstm=True,
                                                       observation_spec=FOOTBALL_SPEC)),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_numpy_matches_torch(tmp_path, case) -> None:
    space, action_space, kw = CASES[case]
    net = _net(space, action_space, **kw)
    path = export_policy(tmp_path / case, net, action_space, walker="boxhead",
                         walker_version="2020", metadata={"note": case})
    meta = json.loads(path.with_suffix(".json").read_text())
    assert meta["format"] == "humanoid-football-policy" and meta["version"] == 2
    assert meta["action_space"] == ("joints" if case == "mlp" else "npmp_latent")
    assert meta["note"] == case and meta["walker"] == "boxhead"
    if case.startswith("football"):
        assert "unused" not in meta["observation_keys"]
    policy = load_policy(path)
    assert isinstance(policy, Policy)
    observations = _observations(space, 6)
    mean, std = _torch_unroll(net, observations)
    state = policy.initial_state()
    for t, obs in enumerate(observations):
        dist, state = policy.distribution(obs, state)
        np.testing.assert_allclose(dist.mean, mean[t], atol=1e-5)
        np.testing.assert_allclose(dist.std, std[t], atol=1e-5)
    # The stateful API: deterministic mean mapped to the env, reset() restarts the history.
    policy.reset()
    first = policy(observations[0])
    expected = np.clip(mean[0], -1, 1) * 1.5 + 0.5 if case == "mlp" else mean[0]
    np.testing.assert_allclose(first, expected, atol=1e-5)
    policy(observations[1])
    policy.reset()
    np.testing.assert_allclose(policy(observations[0]), first, atol=1e-6)


def test_seeded_sampling_and_batches(tmp_path) -> None:
    net = _net(BOX, LATENT, use_lstm=False)
    path = export_policy(tmp_path / "p", net, LATENT)
    obs = _observations(BOX, 3)
    a = [load_policy(path, seed=7)(o, sample=True) for o in obs]
    b = [load_policy(path, seed=7)(o, sample=True) for o in obs]
    np.testing.assert_array_equal(a, b)
    policy = load_policy(path)
    dist, _ = policy.distribution(np.stack(obs), ())
    assert isinstance(dist, ActionDistribution) and dist.mean.shape == (3, 5)
    assert not np.allclose(a[0], policy(obs[0]))  # A sample is not the mean.
    assert np.isfinite(dist.log_prob(dist.mean)).all()


def test_load_validates_against_metadata(tmp_path) -> None:
    from safetensors.numpy import load_file, save_file

    path = export_policy(tmp_path / "p", _net(BOX, JOINTS, use_lstm=False), JOINTS)
    tensors = load_file(str(path))
    name = "mean.weight"
    bad = dict(tensors, **{name: np.full_like(tensors[name], np.nan)})
    save_file(bad, str(tmp_path / "nan.safetensors"))
    (tmp_path / "nan.json").write_text(path.with_suffix(".json").read_text())
    with pytest.raises(ValueError, match=r"nan\.safetensors.*'mean\.weight'.*non-finite"):
        load_policy(tmp_path / "nan")
    bad = dict(tensors, **{name: tensors[name][:, :3].copy()})
    save_file(bad, str(tmp_path / "shape.safetensors"))
    (tmp_path / "shape.json").write_text(path.with_suffix(".json").read_text())
    with pytest.raises(ValueError, match=r"'mean\.weight' has shape"):
        load_policy(tmp_path / "shape.json")
    meta = json.loads(path.with_suffix(".json").read_text())
    del meta["tensors"]["std.bias"]
    (tmp_path / "p.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"unexpected \['std\.bias'\]"):
        load_policy(path)
    with pytest.raises(FileNotFoundError):
        load_policy(tmp_path / "missing")
    policy = NumpyPolicy(tensors, json.loads(path.with_suffix(".json").read_text()))
    with pytest.raises(ValueError, match="shape"):
        policy(np.zeros(5, np.float32))


class _Payload:
    def __reduce__(self):
        return (open, (str(MARKER), "w"))


MARKER = None


def test_crafted_file_cannot_run_code(tmp_path) -> None:
    """A pickle disguised as a policy is rejected without being unpickled."""
    global MARKER
    MARKER = tmp_path / "pwned"
    path = export_policy(tmp_path / "p", _net(BOX, JOINTS, use_lstm=False), JOINTS)
    evil = tmp_path / "evil.safetensors"
    evil.write_bytes(pickle.dumps(_Payload()))
    (tmp_path / "evil.json").write_text(path.with_suffix(".json").read_text())
    with pytest.raises(ValueError, match="evil.safetensors"):
        load_policy(evil)
    assert not MARKER.exists()
    meta = json.loads(path.with_suffix(".json").read_text())
    meta["format"] = "pickle"
    (tmp_path / "p.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="format 'pickle'"):
        load_policy(path)


def test_loading_does_not_import_torch(tmp_path) -> None:
    path = export_policy(tmp_path / "p", _net(FOOTBALL, LATENT, use_lstm=True,
                                              observation_spec=FOOTBALL_SPEC), LATENT)
    code = ("import sys, numpy as np; from baselines.policy import load_policy; "
            f"p = load_policy({str(path)!r}); "
            "p({k: np.zeros(s) for k, s in p.shapes.items()}); "
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_football_policies_take_any_player_count_and_expose_the_torso(tmp_path) -> None:
    """Player attention is count-invariant: NumPy equals torch with more opponents than in
    training; ``representation`` is the torso output (feed-forward) or the LSTM (h, c)."""
    for use_lstm in (False, True):
        net = _net(FOOTBALL, LATENT, use_lstm=use_lstm, observation_spec=FOOTBALL_SPEC)
        policy = load_policy(export_policy(tmp_path / f"p{use_lstm}", net, LATENT))
        obs = _observations(FOOTBALL, 1)[0]
        obs["opponents"] = np.random.default_rng(2).standard_normal((3, 5)).astype(np.float32)
        batch = {k: v[None] for k, v in obs.items()}
        state = policy.initial_state(1)
        dist, nxt = policy.distribution(batch, state)
        with torch.no_grad():
            t_obs = {k: torch.as_tensor(v[None]) for k, v in batch.items()}
            z, t_state = net.torso(t_obs, net.initial_state(1))
            mean = net(t_obs, net.initial_state(1))[0][0].numpy()
        np.testing.assert_allclose(dist.mean, mean, atol=1e-5)
        expected = torch.cat(t_state, -1).numpy() if use_lstm else z[0].numpy()
        np.testing.assert_allclose(policy.representation(batch, state), expected, atol=1e-5)
    obs["opponents"] = obs["opponents"][:, :4]
    with pytest.raises(ValueError, match=r"'opponents'.*expected \(n, 5\)"):
        policy.distribution(obs, policy.initial_state())


def test_decoder_is_recorded_without_local_paths_and_found_after_a_move(tmp_path) -> None:
    """A latent policy names its decoder by name and hash; a path only relative to the policy
    file (none for the shipped decoder), so shared files leak no home directory and a run
    folder moved elsewhere still finds its own decoder."""
    import shutil

    from wrappers.npmp import shipped_decoder_path

    latent = _box(60)
    net = _net(BOX, latent)
    shipped = tmp_path / "a" / "shipped.json"
    export_policy(shipped, net, latent, decoder=shipped_decoder_path("2019"))
    assert "path" not in json.loads(shipped.read_text())["decoder"]

    run = tmp_path / "run"
    (run / "npmp").mkdir(parents=True)
    own = shutil.copy(shipped_decoder_path("2019"), run / "npmp" / "own_decoder.safetensors")
    export_policy(run / "policies" / "agent_0", net, latent, decoder=own)
    text = (run / "policies" / "agent_0.json").read_text()
    assert json.loads(text)["decoder"]["path"] == "../npmp/own_decoder.safetensors"
    assert str(tmp_path) not in text
    moved = shutil.move(run, tmp_path / "elsewhere")
    policy = load_policy(f"{moved}/policies/agent_0.json")
    assert policy.decoder.latent_size == 60
