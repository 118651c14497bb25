"""Per-snippet tracking experts trained by PPO (paper, Section 3.2; as MoCapAct).

Files of one expert in ``experts/``:

* ``<snippet>.safetensors`` + ``<snippet>.json``: the shareable expert, what rollouts and
  evaluation load (:func:`load_expert`, NumPy, no pickle). The safetensors file holds the
  deterministic policy MLP ``layers.<i>.weight`` / ``.bias`` (tanh hidden layers, linear
  output, then clipped to [-1, 1] like SB3's ``predict``) and, for an expert trained with
  observation normalisation (``TrackConfig.normalize_observations``), ``obs_mean`` /
  ``obs_std``: the policy sees ``clip((obs - obs_mean) / obs_std, -obs_clip, obs_clip)``
  (SB3 ``VecNormalize``'s running statistics, frozen at export). Its header key ``expert``
  and the JSON hold the metadata (``format``, ``observation_size``, ``action_size``,
  ``hidden``, ``obs_clip`` (null without normalisation), the env settings) and the JSON also
  the training record (timesteps, tracking quality). Files of format ``stage1-expert/1``
  (no normalisation) still load.
* ``<snippet>.zip``: the SB3 checkpoint, the *private resume format* of the run's own folder.
  ``PPO.load`` unpickles parts of it, so a resume first checks ``<snippet>.zip.sig``, an
  HMAC under the user's own key (``baselines.common.signing``), and refuses a ``.zip`` it
  did not write (copied from someone else, or edited). With observation normalisation the
  zip also holds the running statistics (attribute ``obs_norm_state``), so model and
  statistics are written in one atomic file.

Exact resumes: checkpoints are written at rollout boundaries (after an update, before the
next rollout), and every rollout starts from a fresh env reset with the torch and NumPy RNGs
seeded from (seed, rollout index). A rollout therefore depends only on the parameters and
optimiser state the checkpoint holds, so an expert killed and resumed equals one trained
without interruption (same updates, same parameters).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from baselines.common.files import atomic_path, plain_name
from baselines.common.signing import check_signature, signed_write
from baselines.mocap.clip import Clip
from baselines.stage1.config import Stage1Config
from baselines.stage1.tracking_env import expert_env


def make_env(snippet: Clip, cfg: Stage1Config, random_start: bool = True):
    t = cfg.track
    return expert_env([snippet], residual_scale=t.residual_scale, ref_steps=t.ref_steps,
                      termination_threshold=t.termination_threshold, random_start=random_start,
                      walker_version=cfg.walker_version, control_timestep=cfg.control_timestep,
                      min_steps=min(10, max(1, snippet.num_steps - max(t.ref_steps) - 3)))


EXPERT_FORMAT = "humanoid-football/stage1-expert/2"
#: Older format (no observation normalisation) that :meth:`ExpertPolicy.load` still reads.
EXPERT_FORMATS = ("humanoid-football/stage1-expert/1", EXPERT_FORMAT)
#: Clip of normalised observations (SB3 ``VecNormalize``'s default ``clip_obs``).
OBS_CLIP = 10.0


def _save(model, path: Path) -> None:
    with signed_write(path) as tmp:
        model.save(tmp)  # SB3 keeps the name when it already ends in .zip


def rollout_seed(seed: int, rollout: int) -> int:
    """Seed of the env reset and the RNGs at the start of PPO rollout ``rollout``."""
    return int(np.random.SeedSequence([seed, rollout]).generate_state(1)[0])


def _expert_shapes(metadata) -> dict[str, tuple[int, ...]]:
    from wrappers.npmp import mlp_shapes

    n = int(metadata["observation_size"])
    shapes = mlp_shapes(n, metadata["hidden"], int(metadata["action_size"]))
    if metadata.get("obs_clip") is not None:
        shapes.update(obs_mean=(n,), obs_std=(n,))
    return shapes


class ExpertPolicy:
    """A tracking expert's deterministic policy in NumPy (``predict`` as SB3's)."""

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], metadata: dict,
                 obs_mean: np.ndarray | None = None, obs_std: np.ndarray | None = None):
        self.layers = [(w.astype(np.float32).T.copy(), b.astype(np.float32)) for w, b in layers]
        self.metadata = dict(metadata)
        self.obs_clip = metadata.get("obs_clip")
        if (obs_mean is None) != (self.obs_clip is None) or (obs_mean is None) != (obs_std is None):
            raise ValueError("obs_mean, obs_std and metadata obs_clip go together")
        if obs_mean is not None:
            if not (obs_std > 0).all():
                raise ValueError("obs_std must be positive")
            self.obs_mean = obs_mean.astype(np.float32)
            self.obs_inv_std = (1.0 / obs_std).astype(np.float32)

    @classmethod
    def load(cls, path: str | Path) -> ExpertPolicy:
        """Reads and validates ``<snippet>.safetensors`` (no pickle)."""
        from wrappers.npmp import read_safetensors

        metadata = tensors = None
        for i, file_format in enumerate(EXPERT_FORMATS):
            try:
                metadata, tensors = read_safetensors(path, "expert", file_format, _expert_shapes,
                                                     "a Stage 1 expert file")
                break
            except ValueError as error:
                if "format" not in str(error) or i == len(EXPERT_FORMATS) - 1:
                    raise
        n = len(metadata["hidden"]) + 1
        if metadata.get("obs_clip") is not None and not (tensors["obs_std"] > 0).all():
            raise ValueError(f"{path}: tensor 'obs_std' must be positive")
        return cls([(tensors[f"layers.{i}.weight"], tensors[f"layers.{i}.bias"])
                    for i in range(n)], metadata, tensors.get("obs_mean"), tensors.get("obs_std"))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        h = np.asarray(obs, np.float32)
        if self.obs_clip is not None:
            h = np.clip((h - self.obs_mean) * self.obs_inv_std, -self.obs_clip, self.obs_clip)
        for i, (w, b) in enumerate(self.layers):
            h = h @ w + b
            if i < len(self.layers) - 1:
                h = np.tanh(h)
        return np.clip(h, -1.0, 1.0)

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """``(action, None)`` as ``stable_baselines3`` ``predict`` (always deterministic)."""
        return self(obs), None


def export_expert(model, path: str | Path, metadata: dict, normaliser=None) -> None:
    """Writes an SB3 PPO MlpPolicy's deterministic actor as ``path`` (.safetensors) + .json.

    ``normaliser``: the ``VecNormalize`` the policy was trained behind (None: raw observations);
    its observation statistics are frozen into the file.
    """
    from safetensors.numpy import save_file

    path = Path(path)
    policy = model.policy
    linears = [m for m in policy.mlp_extractor.policy_net if hasattr(m, "weight")]
    linears.append(policy.action_net)
    tensors = {}
    for i, layer in enumerate(linears):
        tensors[f"layers.{i}.weight"] = layer.weight.detach().cpu().numpy().copy()
        tensors[f"layers.{i}.bias"] = layer.bias.detach().cpu().numpy().copy()
    obs_clip = None
    if normaliser is not None and normaliser.norm_obs:
        rms = normaliser.obs_rms
        tensors["obs_mean"] = np.asarray(rms.mean, np.float32).copy()
        tensors["obs_std"] = np.sqrt(np.asarray(rms.var) + normaliser.epsilon).astype(np.float32)
        obs_clip = float(normaliser.clip_obs)
    meta = {"format": EXPERT_FORMAT, "observation_size": int(linears[0].in_features),
            "action_size": int(linears[-1].out_features),
            "hidden": [int(m.out_features) for m in linears[:-1]], "activation": "tanh",
            "output": "clip(-1, 1)", "obs_clip": obs_clip, **metadata}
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


def training_env(snippet: Clip, cfg: Stage1Config):
    """SB3 VecEnv of ``cfg.track.n_envs`` expert envs stepped by native threads
    (``football_env.vector.ThreadedSyncVectorEnv`` behind ``wrappers.SB3VecEnv``, the
    transitions of SB3's ``DummyVecEnv``), behind ``VecNormalize`` when the config
    normalises observations (``normalize_observations``) or rewards (``normalize_rewards``)."""
    from gymnasium.vector import AutoresetMode
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from football_env.vector import ChunkRunner, ThreadedSyncVectorEnv
    from wrappers import SB3VecEnv

    t = cfg.track
    envs = ThreadedSyncVectorEnv([make_env(snippet, cfg) for _ in range(t.n_envs)],
                                 ChunkRunner(t.n_envs), AutoresetMode.SAME_STEP)
    venv = VecMonitor(SB3VecEnv(envs))
    if t.normalize_observations or t.normalize_rewards:
        venv = VecNormalize(venv, norm_obs=t.normalize_observations,
                            norm_reward=t.normalize_rewards, clip_obs=OBS_CLIP, gamma=t.gamma)
    return venv


def _normaliser_state(normaliser) -> dict | None:
    """VecNormalize's running statistics as plain arrays (saved inside the SB3 zip)."""
    if normaliser is None:
        return None
    state = {"returns": np.asarray(normaliser.returns).copy()}
    for name in ("obs_rms", "ret_rms"):
        rms = getattr(normaliser, name)
        state[name] = {"mean": np.asarray(rms.mean).copy(), "var": np.asarray(rms.var).copy(),
                       "count": float(rms.count)}
    return state


def _set_normaliser_state(venv, state: dict | None, path: Path) -> None:
    from stable_baselines3.common.vec_env import VecNormalize

    if isinstance(venv, VecNormalize) != (state is not None):
        raise ValueError(f"{path}: checkpoint and config disagree on normalisation (resume with "
                         "the configuration that wrote it)")
    if state is None:
        return
    venv.returns = state["returns"].copy()
    for name in ("obs_rms", "ret_rms"):
        rms = getattr(venv, name)
        rms.mean, rms.var = state[name]["mean"].copy(), state[name]["var"].copy()
        rms.count = state[name]["count"]


def train_expert(snippet: Clip, cfg: Stage1Config, out_dir: str | Path,
                 position: int = 0, callback=None) -> dict:
    """Trains (or resumes) the PPO expert of one snippet; returns its JSON record.

    With ``cfg.track.select_every`` > 0 the policy is evaluated (tracked fraction from the
    snippet's start, deterministic) at the first rollout boundary after every
    ``select_every`` steps and at the end, and the shareable expert is the best policy seen
    (ties go to the later one): PPO's tracked fraction oscillates between updates (e.g.
    0.78 at 50 k steps, 0.48 at 61 k on 02_01), and an evaluation costs one snippet's length
    of env steps. The record's ``selected_timesteps`` says which policy was kept. The first
    selection is of the initial policy (zero residual: holding the reference pose), and with
    ``cfg.track.stop_at_fraction`` training stops at the first selection that reaches it
    (lying and standing snippets that holding the pose already tracks cost one evaluation).

    ``callback(model)`` (tests) runs after every env step and may raise to interrupt.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from baselines.common.files import remove_stale_temporaries
    from baselines.common.progress import progress

    torch.set_num_threads(1)
    t = cfg.track
    out_dir = Path(out_dir)
    remove_stale_temporaries(out_dir)
    path = out_dir / f"{snippet.name}.zip"
    expert_path = out_dir / f"{snippet.name}.safetensors"
    venv = training_env(snippet, cfg)
    if path.exists():
        check_signature(path, f"; delete it to train expert {snippet.name!r} from the start "
                              "(the shareable .safetensors / .json experts load without it)")
        # Private resume file of this folder. force_reset=False: no extra env reset before the
        # first rollout, which would add a sample to the normaliser's running statistics.
        model = PPO.load(path, env=venv, device="cpu", force_reset=False)
        _set_normaliser_state(venv, getattr(model, "obs_norm_state", None), path)
    else:
        model = PPO("MlpPolicy", venv, n_steps=t.n_steps, batch_size=t.batch_size,
                    n_epochs=t.n_epochs, learning_rate=t.learning_rate, gamma=t.gamma,
                    gae_lambda=t.gae_lambda,
                    policy_kwargs={"net_arch": list(t.net_arch), "log_std_init": t.log_std_init},
                    seed=cfg.seed, device="cpu", verbose=0)
        model.best_record = None
        model.last_selection = -t.select_every  # the first selection is of the initial policy
    normaliser = venv if isinstance(venv, VecNormalize) else None
    eval_env = make_env(snippet, cfg, random_start=False)

    def policy(obs):
        if normaliser is not None:
            obs = normaliser.normalize_obs(obs)
        return model.predict(obs, deterministic=True)[0]

    def record_now() -> dict:
        fraction, reward = tracked_fraction(policy, eval_env, t.eval_episodes, cfg.seed)
        return {"snippet": snippet.name, "timesteps": int(model.num_timesteps),
                "selected_timesteps": int(model.num_timesteps),
                "updates": int(model._n_updates), "tracked_fraction": fraction,
                "mean_reward": reward, "steps": snippet.num_steps,
                "residual_scale": t.residual_scale, "walker_version": cfg.walker_version,
                "control_timestep": cfg.control_timestep,
                "ref_steps": [int(k) for k in t.ref_steps]}

    def select() -> None:
        """Evaluates the current policy; exports it if it is the best so far."""
        record = record_now()
        best = model.best_record
        if best is None or record["tracked_fraction"] >= best["tracked_fraction"]:
            export_expert(model, expert_path, record, normaliser)
            model.best_record = record
        model.last_selection = int(model.num_timesteps)

    def save() -> None:
        model.obs_norm_state = _normaliser_state(normaliser)
        _save(model, path)

    def reached() -> bool:
        best = model.best_record
        return (t.select_every > 0 and t.stop_at_fraction is not None and best is not None
                and best["tracked_fraction"] >= t.stop_at_fraction)

    rollout_size = model.n_steps * model.n_envs
    remaining = t.timesteps - model.num_timesteps
    if remaining > 0 and not reached():
        bar = progress(total=t.timesteps, initial=model.num_timesteps,
                       desc=f"expert {snippet.name}", position=position, leave=True, unit="step")

        class Rollouts(BaseCallback):
            """Selects and checkpoints at rollout boundaries; seeds each rollout from its index."""

            def __init__(self):
                super().__init__()
                self.last_save = model.num_timesteps

            def _on_rollout_start(self) -> None:
                m = self.model
                if t.select_every and m.num_timesteps - m.last_selection >= t.select_every:
                    select()
                    if reached():
                        save()
                        raise _TargetReached
                if m.num_timesteps - self.last_save >= t.checkpoint_every:
                    save()
                    self.last_save = m.num_timesteps
                seed = rollout_seed(cfg.seed, m.num_timesteps // rollout_size)
                torch.manual_seed(seed)
                np.random.seed(seed % 2**32)  # SB3 shuffles minibatches with np.random
                self.training_env.seed(seed)
                m._last_obs = self.training_env.reset()
                m._last_episode_starts = np.ones(self.training_env.num_envs, dtype=bool)
                if normaliser is not None:
                    m._last_original_obs = normaliser.get_original_obs()

            def _on_step(self) -> bool:
                bar.update(self.training_env.num_envs)
                if callback is not None:
                    callback(self.model)
                return True

        try:
            model.learn(remaining, callback=Rollouts(), reset_num_timesteps=False)
        except _TargetReached:  # raised at a rollout boundary, before any step of it
            pass
        bar.close()
    if not t.select_every:
        record = record_now()
        export_expert(model, expert_path, record, normaliser)
    else:
        if model.last_selection != model.num_timesteps or not expert_path.exists():
            select()
        record = dict(model.best_record, timesteps=int(model.num_timesteps),
                      updates=int(model._n_updates))
        export_expert_record(expert_path, record)
    save()
    return record


class _TargetReached(Exception):
    """The kept policy tracks ``TrackConfig.stop_at_fraction`` of its snippet: stop training."""


def export_expert_record(path: Path, record: dict) -> None:
    """Rewrites the JSON beside an exported expert with ``record`` (the final training record)."""
    meta = json.loads(Path(path).with_suffix(".json").read_text())
    meta.update(record)
    with atomic_path(Path(path).with_suffix(".json")) as tmp:
        tmp.write_text(json.dumps(meta, indent=2))


def load_expert(out_dir: str | Path, name: str) -> ExpertPolicy:
    """The shareable expert ``<name>.safetensors`` of ``out_dir`` (validated, no pickle)."""
    return ExpertPolicy.load(Path(out_dir) / f"{plain_name(name, 'expert name')}.safetensors")


def train_experts(snippets: Sequence[Clip], cfg: Stage1Config, out_dir: str | Path,
                  backend: str = "local", ray_address: str | None = None) -> list[dict]:
    """Trains (or resumes) every snippet's expert; returns their records in snippet order.

    ``backend="local"``: one after another in this process. ``"ray"``: one Ray task per
    snippet (``num_cpus=1``; Ray runs as many at once as the cluster has CPUs), on a local
    instance or ``ray.init(address=ray_address)``. Each task resumes from its snippet's
    checkpoint in ``out_dir`` and Ray retries a task whose worker died, so a killed run or
    task continues where its last checkpoint left it; on a cluster ``out_dir`` must be a
    folder every node sees (a shared filesystem). Same seeds, same experts either way.
    """
    if backend == "local":
        return [train_expert(s, cfg, out_dir, position=i) for i, s in enumerate(snippets)]
    if backend != "ray":
        raise ValueError(f"unknown backend {backend!r}: use 'local' or 'ray'")
    from baselines.common.extras import require

    ray = require("ray", "for --backend ray")
    if not ray.is_initialized():
        kwargs = {"address": ray_address} if ray_address else {}
        ray.init(include_dashboard=False, log_to_driver=False, **kwargs)
    task = ray.remote(num_cpus=1, max_retries=3)(train_expert)
    return ray.get([task.remote(s, cfg, str(out_dir), i) for i, s in enumerate(snippets)])
