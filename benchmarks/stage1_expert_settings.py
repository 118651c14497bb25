"""Tracked fraction against env steps of one Stage 1 PPO expert under given settings.

    python benchmarks/stage1_expert_settings.py --clips runs/stage1/clips.npz --snippet 02_01 \\
        --norm-obs --n-envs 4 --n-steps 512 --batch 512 --epochs 10 --log-std -1 \\
        --residual 0.5 --steps 60000 --eval-every 5000 --tag D

The harness behind the settings table of docs/stage1.md ("Choosing the expert settings"):
it trains SB3 PPO (or ``--algo sac``) on ``baselines.stage1.experts.make_env`` and prints,
every ``--eval-every`` steps, one JSON line with the fraction of the snippet tracked from its
start (deterministic policy, ``experts.tracked_fraction``), the mean training episode length,
wall time and load average; the peer measured in the same run is holding the reference pose
(zero residual), printed first. Lines also go to ``--log`` (default ``sweep_<tag>.jsonl``).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace

import gymnasium as gym
import numpy as np


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--clips", required=True, help="clips.npz of `python -m baselines.stage1 "
                                                  "convert`")
    p.add_argument("--snippet", default="02_01")
    p.add_argument("--tag", required=True)
    p.add_argument("--log", default=None)
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--eval-every", type=int, default=10_000)
    p.add_argument("--n-envs", type=int, default=1)
    p.add_argument("--n-steps", type=int, default=2048, help="PPO rollout length per env")
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.95)
    p.add_argument("--lam", type=float, default=0.95)
    p.add_argument("--net", default="256,256")
    p.add_argument("--log-std", type=float, default=-1.5)
    p.add_argument("--residual", type=float, default=0.3)
    p.add_argument("--norm-obs", action="store_true")
    p.add_argument("--norm-rew", action="store_true")
    p.add_argument("--p-start0", type=float, default=0.0,
                   help="probability that a training episode starts at step 0")
    a = p.parse_args()

    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from baselines.mocap.clip import load_clips
    from baselines.stage1.config import small
    from baselines.stage1.experts import make_env, tracked_fraction

    torch.set_num_threads(1)
    snippet = next(s for s in load_clips(a.clips) if s.name == a.snippet)
    cfg = small()
    cfg.track = replace(cfg.track, residual_scale=a.residual)

    class StartAtZero(gym.Wrapper):
        def reset(self, *, seed=None, options=None):
            if seed is not None or not hasattr(self, "rng"):
                self.rng = np.random.default_rng(seed or 0)
            if self.rng.random() < a.p_start0:
                options = {**(options or {}), "start_step": 0}
            return self.env.reset(seed=seed, options=options)

    def env_fn():
        env = make_env(snippet, cfg)
        return Monitor(StartAtZero(env) if a.p_start0 > 0 else env)

    venv = DummyVecEnv([env_fn] * a.n_envs)
    if a.norm_obs or a.norm_rew:
        venv = VecNormalize(venv, norm_obs=a.norm_obs, norm_reward=a.norm_rew, gamma=a.gamma)
    kwargs = {"net_arch": [int(x) for x in a.net.split(",")], "log_std_init": a.log_std}
    if a.algo == "sac":
        model = SAC("MlpPolicy", venv, learning_rate=a.lr, batch_size=a.batch, gamma=a.gamma,
                    learning_starts=2000, policy_kwargs=kwargs, seed=0, device="cpu")
    else:
        model = PPO("MlpPolicy", venv, n_steps=a.n_steps, batch_size=a.batch,
                    n_epochs=a.epochs, learning_rate=a.lr, gamma=a.gamma, gae_lambda=a.lam,
                    policy_kwargs=kwargs, seed=0, device="cpu")
    eval_env = make_env(snippet, cfg, random_start=False)
    log = open(a.log or f"sweep_{a.tag}.jsonl", "w")
    start = time.time()

    def emit(record):
        line = json.dumps(record)
        print(line, flush=True)
        log.write(line + "\n")
        log.flush()

    def policy(obs):
        if isinstance(venv, VecNormalize) and a.norm_obs:
            obs = venv.normalize_obs(obs)
        return model.predict(obs, deterministic=True)[0]

    def evaluate():
        fraction, reward = tracked_fraction(policy, eval_env, 1, 0)
        lengths = [e["l"] for e in (model.ep_info_buffer or [])]
        emit({"tag": a.tag, "steps": int(model.num_timesteps),
              "wall": round(time.time() - start, 1), "fraction": round(fraction, 3),
              "reward": round(reward, 3), "load": round(os.getloadavg()[0], 2),
              "ep_len": round(float(np.mean(lengths)), 1) if lengths else None})

    hold = tracked_fraction(lambda obs: np.zeros(56, np.float32), eval_env, 1, 0)
    emit({"settings": vars(a), "hold_pose_fraction": round(hold[0], 3)})

    class Every(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next = a.eval_every

        def _on_step(self) -> bool:
            if self.model.num_timesteps >= self.next:
                self.next += a.eval_every
                evaluate()
            return True

    evaluate()
    model.learn(a.steps, callback=Every())
    evaluate()


if __name__ == "__main__":
    main()
