"""Per-snippet tracking experts trained by PPO (paper, Section 3.2; as MoCapAct).

Files of one expert in ``experts/``:

* ``<snippet>.safetensors`` + ``<snippet>.json``: the shareable expert, what rollouts and
  evaluation load (:func:`load_expert`, NumPy, no pickle). The safetensors file holds the
  deterministic policy MLP ``layers.<i>.weight`` / ``.bias`` (tanh hidden layers, linear
  output, then clipped to [-1, 1] like SB3's ``predict``); its header key ``expert`` and the
  JSON hold the metadata (``format``, ``observation_size``, ``action_size``, ``hidden``, the
  env settings) and the JSON also the training record (timesteps, tracking quality).
* ``<snippet>.zip``: the SB3 checkpoint, the *private resume format* of the run's own folder.
  ``PPO.load`` unpickles parts of it, so only resume from folders you wrote yourself; never
  load a shared ``.zip``.

Exact resumes: checkpoints are written at rollout boundaries (after an update, before the
next rollout), and every rollout starts from a fresh env reset with the torch and NumPy RNGs
seeded from (seed, rollout index). A rollout therefore depends only on the parameters and
optimiser state the checkpoint holds, so an expert killed and resumed equals one trained
without interruption (same updates, same parameters).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from baselines.common.files import atomic_path
from baselines.mocap.clip import Clip
from baselines.stage1.config import Stage1Config
from baselines.stage1.tracking_env import expert_env


def make_env(snippet: Clip, cfg: Stage1Config, random_start: bool = True):
    t = cfg.track
    return expert_env([snippet], residual_scale=t.residual_scale, ref_steps=t.ref_steps,
                      termination_threshold=t.termination_threshold, random_start=random_start,
                      walker_version=cfg.walker_version, control_timestep=cfg.control_timestep,
                      min_steps=min(10, max(1, snippet.num_steps - max(t.ref_steps) - 3)))


EXPERT_FORMAT = "humanoid-football/stage1-expert/1"


def _save(model, path: Path) -> None:
    with atomic_path(path) as tmp:
        model.save(tmp)  # SB3 keeps the name when it already ends in .zip


def rollout_seed(seed: int, rollout: int) -> int:
    """Seed of the env reset and the RNGs at the start of PPO rollout ``rollout``."""
    return int(np.random.SeedSequence([seed, rollout]).generate_state(1)[0])


def _expert_shapes(metadata) -> dict[str, tuple[int, ...]]:
    from wrappers.npmp import mlp_shapes

    return mlp_shapes(int(metadata["observation_size"]), metadata["hidden"],
                      int(metadata["action_size"]))


class ExpertPolicy:
    """A tracking expert's deterministic policy in NumPy (``predict`` as SB3's)."""

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], metadata: dict):
        self.layers = [(w.astype(np.float32).T.copy(), b.astype(np.float32)) for w, b in layers]
        self.metadata = dict(metadata)

    @classmethod
    def load(cls, path: str | Path) -> ExpertPolicy:
        """Reads and validates ``<snippet>.safetensors`` (no pickle)."""
        from wrappers.npmp import read_safetensors

        metadata, tensors = read_safetensors(path, "expert", EXPERT_FORMAT, _expert_shapes,
                                             "a Stage 1 expert file")
        n = len(metadata["hidden"]) + 1
        return cls([(tensors[f"layers.{i}.weight"], tensors[f"layers.{i}.bias"])
                    for i in range(n)], metadata)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        h = np.asarray(obs, np.float32)
        for i, (w, b) in enumerate(self.layers):
            h = h @ w + b
            if i < len(self.layers) - 1:
                h = np.tanh(h)
        return np.clip(h, -1.0, 1.0)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """``(action, None)`` as ``stable_baselines3`` ``predict`` (always deterministic)."""
        return self(obs), None


def export_expert(model, path: str | Path, metadata: dict) -> None:
    """Writes an SB3 PPO MlpPolicy's deterministic actor as ``path`` (.safetensors) + .json."""
    from safetensors.numpy import save_file

    path = Path(path)
    policy = model.policy
    linears = [m for m in policy.mlp_extractor.policy_net if hasattr(m, "weight")]
    linears.append(policy.action_net)
    tensors = {}
    for i, layer in enumerate(linears):
        tensors[f"layers.{i}.weight"] = layer.weight.detach().cpu().numpy().copy()
        tensors[f"layers.{i}.bias"] = layer.bias.detach().cpu().numpy().copy()
    meta = {"format": EXPERT_FORMAT, "observation_size": int(linears[0].in_features),
            "action_size": int(linears[-1].out_features),
            "hidden": [int(m.out_features) for m in linears[:-1]], "activation": "tanh",
            "output": "clip(-1, 1)", **metadata}
    for name, value in tensors.items():
        if not np.isfinite(value).all():
            raise ValueError(f"expert for {path}: tensor {name!r} has non-finite values")
    text = json.dumps(meta, indent=2)
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata={"expert": json.dumps(meta)})
    with atomic_path(path.with_suffix(".json")) as tmp:
        tmp.write_text(text)


def tracked_fraction(policy, env, episodes: int, seed: int = 0,
                     from_start: bool = True) -> tuple[float, float]:
    """Mean fraction of the remaining snippet tracked before termination, and mean reward/step.

    ``policy(obs) -> action`` acts in ``env``'s action space (deterministic experts).
    """
    fractions, rewards = [], []
    base = env.unwrapped
    for k in range(episodes):
        options = {"start_step": 0} if from_start else None
        obs, _ = env.reset(seed=seed + k, options=options)
        total, n, ret = base.final_step - base.step_index, 0, 0.0
        while True:
            obs, r, terminated, truncated, _ = env.step(policy(obs))
            n, ret = n + 1, ret + r
            if terminated or truncated:
                break
        fractions.append(n / total)
        rewards.append(ret / n)
    return float(np.mean(fractions)), float(np.mean(rewards))


def train_expert(snippet: Clip, cfg: Stage1Config, out_dir: str | Path,
                 position: int = 0, callback=None) -> dict:
    """Trains (or resumes) the PPO expert of one snippet; returns its JSON record.

    ``callback(model)`` (tests) runs after every env step and may raise to interrupt.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from baselines.common.files import remove_stale_temporaries
    from baselines.common.progress import progress

    torch.set_num_threads(1)
    t = cfg.track
    out_dir = Path(out_dir)
    remove_stale_temporaries(out_dir)
    path = out_dir / f"{snippet.name}.zip"
    env = make_env(snippet, cfg)
    if path.exists():
        model = PPO.load(path, env=env, device="cpu")  # private resume file of this folder
    else:
        model = PPO("MlpPolicy", env, n_steps=t.n_steps, batch_size=t.batch_size,
                    n_epochs=t.n_epochs, learning_rate=t.learning_rate, gamma=t.gamma,
                    policy_kwargs={"net_arch": list(t.net_arch), "log_std_init": t.log_std_init},
                    seed=cfg.seed, device="cpu", verbose=0)
    rollout_size = model.n_steps * model.n_envs
    remaining = t.timesteps - model.num_timesteps
    if remaining > 0:
        bar = progress(total=t.timesteps, initial=model.num_timesteps,
                       desc=f"expert {snippet.name}", position=position, leave=True, unit="step")

        class Rollouts(BaseCallback):
            """Checkpoints at rollout boundaries; seeds each rollout from its index."""

            def __init__(self):
                super().__init__()
                self.last_save = model.num_timesteps

            def _on_rollout_start(self) -> None:
                m = self.model
                if m.num_timesteps - self.last_save >= t.checkpoint_every:
                    _save(m, path)
                    self.last_save = m.num_timesteps
                seed = rollout_seed(cfg.seed, m.num_timesteps // rollout_size)
                torch.manual_seed(seed)
                np.random.seed(seed % 2**32)  # SB3 shuffles minibatches with np.random
                self.training_env.seed(seed)
                m._last_obs = self.training_env.reset()
                m._last_episode_starts = np.ones(self.training_env.num_envs, dtype=bool)

            def _on_step(self) -> bool:
                bar.update(self.training_env.num_envs)
                if callback is not None:
                    callback(self.model)
                return True

        model.learn(remaining, callback=Rollouts(), reset_num_timesteps=False)
        bar.close()
        _save(model, path)
    eval_env = make_env(snippet, cfg, random_start=False)

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    fraction, reward = tracked_fraction(policy, eval_env, t.eval_episodes, cfg.seed)
    record = {"snippet": snippet.name, "timesteps": int(model.num_timesteps),
              "updates": int(model._n_updates), "tracked_fraction": fraction,
              "mean_reward": reward, "steps": snippet.num_steps,
              "residual_scale": t.residual_scale, "walker_version": cfg.walker_version,
              "control_timestep": cfg.control_timestep,
              "ref_steps": [int(k) for k in t.ref_steps]}
    export_expert(model, out_dir / f"{snippet.name}.safetensors", record)
    return record


def load_expert(out_dir: str | Path, name: str) -> ExpertPolicy:
    """The shareable expert ``<name>.safetensors`` of ``out_dir`` (validated, no pickle)."""
    return ExpertPolicy.load(Path(out_dir) / f"{name}.safetensors")
