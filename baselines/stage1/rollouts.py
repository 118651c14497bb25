"""Noisy expert rollouts for distillation (paper, Section 3.2).

"Each training trajectory was obtained from a tracking policy by starting the
episode at a random time within the corresponding reference motion snippet and
performing a rollout until the end of the reference clip, acting according to
the tracking policy in the presence of action noise." A rollout also ends when
the tracking error terminates the episode.

File format (HDF5, ``rollouts.h5``; see docs/stage1.md):

* root attributes: ``format`` = "humanoid-football/stage1-rollouts/1",
  ``proprio_keys``, ``proprio_sizes`` (JSON lists), ``reference_dim``,
  ``ref_steps``, ``control_timestep``, ``walker_version``, ``action_noise``,
  ``dagger_rounds`` (DAgger rounds appended, 0 for expert rollouts only; files without
  it have none);
* ``rollouts/<i>`` groups with datasets ``proprio`` (L, P) float32 (proprioception
  x_t flattened in ``proprio_keys`` order), ``reference`` (L, R) float32 (the
  ``reference`` observation: x_{t+1:t+k} relative to x_t), ``action`` (L, 56)
  float32 (noiseless expert action a_t, absolute controls), ``applied_action``
  (L, 56) (with noise; in DAgger rollouts the NPMP's controls) and ``reward`` (L,);
  attributes ``snippet``,
  ``start_step``, ``terminated``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from baselines.common.files import atomic_path
from baselines.mocap.clip import Clip
from baselines.npmp.data import Rollout
from baselines.stage1.config import Stage1Config
from baselines.stage1.tracking_env import REFERENCE_KEY

FORMAT = "humanoid-football/stage1-rollouts/1"


def rollout_expert(model, env, episodes: int, noise: float, rng: np.random.Generator,
                   seed: int = 0, driver=None) -> list[Rollout]:
    """Noisy rollouts of one expert in its (residual, flat) expert env from random starts.

    ``driver`` (``policy(obs) -> controls`` with ``reset()``, e.g. the NPMP in the loop):
    it acts instead of the expert, which still labels every visited state with its own
    action (DAgger, Ross et al. 2011): the data then covers the states the driver reaches.
    """
    flat, base = env.env, env.unwrapped
    out = []
    for k in range(episodes):
        obs, _ = base.reset(seed=seed + k)
        if driver is not None:
            driver.reset()
        start = base.step_index
        rows: dict[str, list] = {n: [] for n in ("proprio", "reference", "action", "applied",
                                                 "reward")}
        terminated = False
        while True:
            flat_obs = flat.observation(obs)
            residual = model.predict(flat_obs, deterministic=True)[0]
            action = env.action(residual)
            acting = action if driver is None else driver(obs)
            applied = np.clip(acting + noise * rng.standard_normal(action.shape), -1.0, 1.0)
            rows["proprio"].append(flat_obs[: -obs[REFERENCE_KEY].size])
            rows["reference"].append(obs[REFERENCE_KEY])
            rows["action"].append(action)
            rows["applied"].append(applied)
            obs, reward, terminated, truncated, _ = base.step(applied)
            rows["reward"].append(reward)
            if terminated or truncated:
                break
        out.append(Rollout(base.clips[base.clip_index].name, start, bool(terminated),
                           *(np.asarray(rows[n], dtype=np.float32)
                             for n in ("proprio", "reference", "action", "applied", "reward"))))
    return out


def write_rollouts(path: str | Path, rollouts: list[Rollout], base_env, noise: float,
                   dagger_rounds: int = 0) -> None:
    """Writes rollouts in the format of the module docstring, atomically."""
    import h5py

    keys = list(base_env.proprio_keys)
    sizes = [int(np.prod(base_env.observation_space[k].shape)) for k in keys]
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs.update({
                "format": FORMAT, "proprio_keys": json.dumps(keys),
                "proprio_sizes": json.dumps(sizes),
                "reference_dim": int(base_env.observation_space[REFERENCE_KEY].shape[0]),
                "ref_steps": json.dumps([int(s) for s in base_env.ref_steps]),
                "control_timestep": float(base_env.control_timestep),
                "walker_version": base_env.walker_version, "action_noise": float(noise),
                "dagger_rounds": int(dagger_rounds)})
            group = f.create_group("rollouts")
            for i, r in enumerate(rollouts):
                g = group.create_group(str(i))
                for name in ("proprio", "reference", "action", "applied_action", "reward"):
                    g.create_dataset(name, data=getattr(r, name), compression="gzip")
                g.attrs.update({"snippet": r.snippet, "start_step": r.start_step,
                                "terminated": r.terminated})


def read_rollouts(path: str | Path) -> tuple[dict, list[Rollout]]:
    """(root attributes, rollouts) of a file written by :func:`write_rollouts`."""
    import h5py

    with h5py.File(path, "r") as f:
        attrs = dict(f.attrs)
        if attrs.get("format") != FORMAT:
            raise ValueError(f"{path}: not a Stage 1 rollout file (format {attrs.get('format')!r})")
        for key in ("proprio_keys", "proprio_sizes", "ref_steps"):
            attrs[key] = json.loads(attrs[key])
        rollouts = []
        for name in sorted(f["rollouts"], key=int):
            g = f["rollouts"][name]
            rollouts.append(Rollout(str(g.attrs["snippet"]), int(g.attrs["start_step"]),
                                    bool(g.attrs["terminated"]),
                                    *(np.asarray(g[n]) for n in ("proprio", "reference", "action",
                                                                 "applied_action", "reward"))))
    return attrs, rollouts


def dagger_rounds_done(path: str | Path) -> int:
    """DAgger rounds already appended to a rollout file (0 when it has none)."""
    import h5py

    with h5py.File(path, "r") as f:
        return int(f.attrs.get("dagger_rounds", 0))


def collect(snippets: list[Clip], cfg: Stage1Config, experts_dir: str | Path,
            out_path: str | Path, npmp=None) -> list[Rollout]:
    """Rolls out every snippet's expert ``cfg.rollout.rollouts_per_expert`` times.

    With ``npmp`` (a trained ``baselines.npmp.NPMP``) it is a DAgger round instead: the
    NPMP in the loop (encoder mean -> decoder, as ``evaluate`` drives it) acts, the experts
    label, and the new rollouts are appended to those already in ``out_path`` (seeds offset
    by the round, so every round visits new starts).
    """
    from baselines.common.progress import progress
    from baselines.stage1.evaluate import npmp_tracking_policy
    from baselines.stage1.experts import load_expert, make_env

    previous: list[Rollout] = []
    rounds = 0
    if npmp is not None:
        attrs, previous = read_rollouts(out_path)
        rounds = int(attrs.get("dagger_rounds", 0)) + 1
    rng = np.random.default_rng(cfg.seed if rounds == 0 else [cfg.seed, rounds])
    rollouts: list[Rollout] = []
    env = None
    for i, snippet in enumerate(progress(snippets, desc="rollouts", unit="expert")):
        env = make_env(snippet, cfg)
        model = load_expert(experts_dir, snippet.name)
        driver = (None if npmp is None
                  else npmp_tracking_policy(npmp, env.unwrapped.proprio_keys))
        rollouts += rollout_expert(model, env, cfg.rollout.rollouts_per_expert,
                                   cfg.rollout.action_noise, rng,
                                   seed=cfg.seed + 1000 * i + 100_000 * rounds, driver=driver)
    write_rollouts(out_path, previous + rollouts, env.unwrapped, cfg.rollout.action_noise,
                   rounds)
    return rollouts
