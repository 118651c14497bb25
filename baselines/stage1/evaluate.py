"""Stage 1 evaluation (paper, Section 3.2).

1. Decoder-in-the-loop tracking: the NPMP encoder's mean latent (from the
   reference future) drives the decoder in the tracking env, from the start of
   each snippet, compared with the snippet's expert and with holding the reference
   pose (the controls of the next reference pose, i.e. the expert's zero residual):
   fraction tracked before the termination error exceeds its threshold, mean CoMic
   reward per step.
2. Random latents vs random joints (issue 32's protocol): from football kick-offs (1v1
   humanoid football, 10 s), AR(1) latents z_t = alpha z_{t-1} + sqrt(1 - alpha^2) eps
   through the exported decoder, against uniform random controls; time upright (root above
   ``UPRIGHT_HEIGHT``) and distance travelled while upright.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.mocap.clip import Clip
from baselines.stage1.config import Stage1Config
from baselines.stage1.experts import load_expert, make_env, tracked_fraction
from baselines.stage1.tracking_env import REFERENCE_KEY
from wrappers.npmp import NPMPDecoder

#: Root height (m) below which the V2019 humanoid (standing root height 0.94 m) counts as down.
UPRIGHT_HEIGHT = 0.54
#: A snippet whose first root height exceeds this (m, V2019) starts standing.
STANDING_HEIGHT = 0.75
#: Body scale of each walker version: dm_control's V2020 is the V2019 model rescaled 1.2x.
WALKER_SCALE = {"2019": 1.0, "2020": 1.2}


def upright_height(walker_version: str) -> float:
    """``UPRIGHT_HEIGHT`` scaled to the walker version's body."""
    return UPRIGHT_HEIGHT * WALKER_SCALE[str(walker_version)]


def npmp_tracking_policy(model, proprio_keys):
    """Policy for the (dict-observation) tracking env: encoder mean -> decoder. Has ``reset()``."""
    import torch

    state = {"z": torch.zeros(1, model.latent_size)}

    def policy(obs):
        with torch.no_grad():
            x = torch.from_numpy(np.concatenate([np.ravel(obs[k]) for k in proprio_keys]))[None]
            ref = torch.from_numpy(obs[REFERENCE_KEY])[None]
            z, _ = model.encode(state["z"], ref)
            state["z"] = z
            return model.decode(x.float(), z)[0].numpy()

    policy.reset = lambda: state.update(z=torch.zeros(1, model.latent_size))
    return policy


def _fraction(policy, env, episodes: int, seed: int) -> tuple[float, float]:
    results = []
    for k in range(episodes):
        if hasattr(policy, "reset"):
            policy.reset()
        results.append(tracked_fraction(policy, env, 1, seed + k))
    return tuple(np.mean(results, axis=0))


def compare_tracking(snippets: list[Clip], cfg: Stage1Config, experts_dir: str | Path,
                     model) -> list[dict]:
    """Expert vs NPMP vs hold-pose tracking from step 0 of every snippet."""
    rows = []
    for snippet in snippets:
        env = make_env(snippet, cfg, random_start=False)
        base, expert = env.unwrapped, load_expert(experts_dir, snippet.name)

        def expert_policy(obs, env=env, expert=expert):
            return env.action(expert.predict(env.env.observation(obs), deterministic=True)[0])

        n = cfg.eval.episodes_per_snippet
        ef, er = _fraction(expert_policy, base, n, cfg.seed)
        nf, nr = _fraction(npmp_tracking_policy(model, base.proprio_keys), base, n, cfg.seed)
        hf, hr = _fraction(lambda obs, base=base: base.reference_ctrl(), base, n, cfg.seed)
        rows.append({"snippet": snippet.name, "expert_fraction": ef, "expert_reward": er,
                     "npmp_fraction": nf, "npmp_reward": nr, "hold_fraction": hf,
                     "hold_reward": hr})
    return rows


def random_latent_policy(decoder: NPMPDecoder, rng: np.random.Generator):
    alpha = float(decoder.metadata["ar_alpha"])
    state = {"z": rng.standard_normal(decoder.latent_size)}

    def policy(obs):
        state["z"] = alpha * state["z"] + np.sqrt(1 - alpha ** 2) * rng.standard_normal(
            decoder.latent_size)
        return decoder(decoder.flatten(obs)[None], state["z"][None])[0]

    policy.reset = lambda: state.update(z=rng.standard_normal(decoder.latent_size))
    return policy


def standing_env(snippets: list[Clip], cfg: Stage1Config):
    """Tracking env over the snippets that start standing (all of them if none does)."""
    from baselines.stage1.tracking_env import TrackingEnv

    tall = STANDING_HEIGHT * WALKER_SCALE[str(cfg.walker_version)]
    standing = [s for s in snippets if s.qpos[0, 2] > tall] or snippets
    return TrackingEnv(standing, ref_steps=cfg.track.ref_steps,
                       walker_version=cfg.walker_version, control_timestep=cfg.control_timestep,
                       min_steps=1)


def compare_random(cfg: Stage1Config, decoder_path: str | Path) -> dict:
    """Random AR(1) latents through the decoder vs random joint actions from a football
    kick-off (means over players and episodes).

    ``cfg.eval.random_episodes`` kick-offs of 1v1 humanoid football (``football_env``,
    reset seeds ``cfg.seed + k``), each as long as ``cfg.eval.max_steps`` control steps: every
    player acts by the policy from its own kick-off pose, and counts its steps until its root
    first drops below :func:`upright_height` and its horizontal distance travelled by then.
    Latents and joints use their own RNGs, ``(cfg.seed, 1)`` / ``(cfg.seed, 2)``, so the
    random-joint baseline does not depend on the decoder.
    """
    import football_env

    decoder = NPMPDecoder.load(decoder_path)
    env = football_env.parallel_env(team_size=1, walker_version=cfg.walker_version,
                                    control_timestep=cfg.control_timestep,
                                    time_limit=cfg.eval.max_steps * cfg.control_timestep)
    latent_rng, joint_rng = (np.random.default_rng([cfg.seed, k]) for k in (1, 2))
    out = {}
    for name, make_policy in (
            ("random_latents", lambda: random_latent_policy(decoder, latent_rng)),
            ("random_joints", lambda: lambda obs: joint_rng.uniform(-1, 1, 56))):
        runs = [run for k in range(cfg.eval.random_episodes)
                for run in kickoff_free_run(env, make_policy, cfg.seed + k, cfg.eval.max_steps)]
        steps, dist = np.mean(runs, axis=0)
        out[name] = {"upright_seconds": float(steps * cfg.control_timestep),
                     "distance_m": float(dist), "players": len(runs)}
    env.close()
    return out


def kickoff_free_run(env, make_policy, seed: int, max_steps: int) -> list[tuple[int, float]]:
    """(steps upright, distance (m) travelled while upright) of every player of ``env`` (a
    humanoid ``football_env`` parallel env), each acting by its own ``make_policy()`` from the
    kick-off of ``env.reset(seed=seed)``; a player is down from its root's first drop below
    :func:`upright_height`."""
    obs, _ = env.reset(seed=seed)
    scene = env.unwrapped.game.scene
    agents = list(env.possible_agents)
    policies = {a: make_policy() for a in agents}
    start = scene.data.xpos[scene.root_body, :2].copy()
    down = upright_height(scene.walker_version)
    steps = np.zeros(len(agents), dtype=int)
    fallen_at = start.copy()
    upright = np.ones(len(agents), dtype=bool)
    for _ in range(max_steps):
        obs, _, terminated, truncated, _ = env.step({a: policies[a](obs[a]) for a in agents})
        root = scene.data.xpos[scene.root_body]
        falls = upright & (root[:, 2] < down)
        fallen_at[falls] = root[falls, :2]
        upright &= ~falls
        steps += upright
        if not upright.any() or any(terminated.values()) or any(truncated.values()):
            break
    fallen_at[upright] = scene.data.xpos[scene.root_body[upright], :2]
    distance = np.linalg.norm(fallen_at - start, axis=1)
    return [(int(n), float(d)) for n, d in zip(steps, distance)]


def evaluation_summary(evaluation: dict) -> dict:
    """Means per split of the tracked fractions, and the random-action comparison.

    ``{"train": {"expert": f, "npmp": f, "hold": f, "snippets": n}, "held-out": {...},
    "random_latents": {...}, "random_joints": {...}, "upright_ratio": r}`` from the
    ``evaluation.json`` that ``python -m baselines.stage1 evaluate`` writes.
    """
    summary: dict = {}
    for split in ("train", "held-out"):
        part = [r for r in evaluation["tracking"] if r["split"] == split]
        if part:
            summary[split] = {k: float(np.mean([r[f"{k}_fraction"] for r in part]))
                              for k in ("expert", "npmp", "hold")}
            summary[split]["snippets"] = len(part)
    random = evaluation["random"]
    summary.update(random)
    summary["upright_ratio"] = random["random_latents"]["upright_seconds"] / max(
        random["random_joints"]["upright_seconds"], 1e-9)
    return summary


def weights_sha256(decoder_path: str | Path) -> str:
    """SHA-256 of a decoder file's tensors (names and bytes), not of its metadata: what an
    evaluation measured, unchanged when a resumed ``distill`` rewrites the provenance."""
    import hashlib

    from safetensors import safe_open

    digest = hashlib.sha256()
    with safe_open(str(decoder_path), framework="numpy") as f:
        for name in sorted(f.keys()):
            digest.update(name.encode())
            digest.update(np.ascontiguousarray(f.get_tensor(name)).tobytes())
    return digest.hexdigest()
