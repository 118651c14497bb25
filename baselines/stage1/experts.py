"""Per-snippet tracking experts trained by PPO (paper, Section 3.2; as MoCapAct).

One expert per snippet, checkpointed atomically as ``<snippet>.zip`` (SB3
format) next to ``<snippet>.json`` (timesteps done, tracking quality). A rerun
resumes every expert from its checkpoint until the configured budget is spent.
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


def _save(model, path: Path) -> None:
    with atomic_path(path) as tmp:
        model.save(tmp)  # SB3 keeps the name when it already ends in .zip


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
                 position: int = 0) -> dict:
    """Trains (or resumes) the PPO expert of one snippet; returns its JSON record."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    torch.set_num_threads(1)
    t = cfg.track
    out_dir = Path(out_dir)
    path, meta_path = out_dir / f"{snippet.name}.zip", out_dir / f"{snippet.name}.json"
    env = make_env(snippet, cfg)
    if path.exists():
        model = PPO.load(path, env=env, device="cpu")
    else:
        model = PPO("MlpPolicy", env, n_steps=t.n_steps, batch_size=t.batch_size,
                    n_epochs=t.n_epochs, learning_rate=t.learning_rate, gamma=t.gamma,
                    policy_kwargs={"net_arch": list(t.net_arch), "log_std_init": t.log_std_init},
                    seed=cfg.seed, device="cpu", verbose=0)
    remaining = t.timesteps - model.num_timesteps
    if remaining > 0:
        bar = tqdm(total=t.timesteps, initial=model.num_timesteps, desc=f"expert {snippet.name}",
                   position=position, leave=True, unit="step")

        class Progress(BaseCallback):
            def __init__(self):
                super().__init__()
                self.last_save = model.num_timesteps

            def _on_step(self) -> bool:
                bar.update(self.training_env.num_envs)
                if self.num_timesteps - self.last_save >= t.checkpoint_every:
                    _save(self.model, path)
                    self.last_save = self.num_timesteps
                return True

        model.learn(remaining, callback=Progress(), reset_num_timesteps=False)
        bar.close()
        _save(model, path)
    eval_env = make_env(snippet, cfg, random_start=False)

    def policy(obs):
        return model.predict(obs, deterministic=True)[0]

    fraction, reward = tracked_fraction(policy, eval_env, t.eval_episodes, cfg.seed)
    record = {"snippet": snippet.name, "timesteps": int(model.num_timesteps),
              "tracked_fraction": fraction, "mean_reward": reward,
              "steps": snippet.num_steps, "residual_scale": t.residual_scale}
    with atomic_path(meta_path) as tmp:
        tmp.write_text(json.dumps(record, indent=2))
    return record


def load_expert(out_dir: str | Path, name: str):
    from stable_baselines3 import PPO

    return PPO.load(Path(out_dir) / f"{name}.zip", device="cpu")
