"""NPMP latent actions: the agent acts with a 60-d motor intention z_t (paper, Section 3.2).

"football agents are trained to produce 60-dimension continuous latent motor
intentions, z_t, that are fed into the fixed low-level policy, together with
the proprioception input x". The frozen decoder pi(a_t | x_t, z_t) of Stage 1
(``baselines.npmp``; file format in ``baselines/npmp/export.py``) maps the
current proprioception and z_t to the 56 joint controls.

The decoder runs in NumPy from the safetensors file, so these wrappers need
neither torch nor a GPU (``safetensors`` is imported on first load). Without a
``decoder`` argument they load the decoder shipped with the package for the env's
walker version (:data:`SHIPPED_DECODERS`; its metadata ``provenance`` names the clips,
configuration, command and code version that made it, docs/stage1.md its quality). The
action space is ``Box(-inf, inf, (latent_size,))``: its ``sample()`` draws from
N(0, I), the stationary marginal of the AR(1) latent prior.
"""

from __future__ import annotations

import importlib.resources
import json
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

DECODER_FORMAT = "humanoid-football/npmp-decoder/1"

#: Decoders shipped as package data (``wrappers/data``), by walker version.
SHIPPED_DECODERS: dict[str, str] = {"2019": "npmp_decoder_2019.safetensors"}


def mlp_shapes(inputs: int, hidden: Sequence[int], outputs: int) -> dict[str, tuple[int, ...]]:
    """Shapes of ``layers.<i>.weight`` (out, in) / ``.bias`` (out,) of an MLP."""
    sizes = [int(inputs), *(int(h) for h in hidden), int(outputs)]
    if any(n < 1 for n in sizes):
        raise ValueError(f"layer sizes must be positive, got {sizes}")
    shapes: dict[str, tuple[int, ...]] = {}
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        shapes[f"layers.{i}.weight"], shapes[f"layers.{i}.bias"] = (b, a), (b,)
    return shapes


def decoder_shapes(metadata: Mapping[str, Any]) -> dict[str, tuple[int, ...]]:
    """Every tensor of a decoder file and its shape, as its metadata implies."""
    keys, sizes = list(metadata["proprio_keys"]), [int(s) for s in metadata["proprio_sizes"]]
    if len(keys) != len(sizes):
        raise ValueError(f"{len(keys)} proprio_keys but {len(sizes)} proprio_sizes")
    proprio = sum(sizes)
    shapes = mlp_shapes(proprio + int(metadata["latent_size"]), metadata["hidden"],
                        int(metadata["action_size"]))
    shapes["proprio_mean"] = shapes["proprio_std"] = (proprio,)
    return shapes


def read_safetensors(path: str | Path, key: str, file_format: str,
                     shapes_of: Callable[[Mapping[str, Any]], Mapping[str, tuple[int, ...]]],
                     what: str = "file") -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(metadata, tensors) of a safetensors file whose header key ``key`` holds JSON metadata.

    No pickle is involved. Checks the metadata's ``format``, that the file holds exactly the
    tensors ``shapes_of(metadata)`` names with those shapes, floating and finite; every error
    names the file (and the tensor; ``what`` names the kind of file).
    """
    from baselines.common.extras import require

    safe_open = require("safetensors", f"to read the NPMP {what}").safe_open
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found")
    try:
        with safe_open(str(path), framework="numpy") as f:
            header = f.metadata() or {}
            names = set(f.keys())
            tensors = {name: f.get_tensor(name) for name in names}
    except Exception as error:  # safetensors raises its own error types for corrupt files
        raise ValueError(f"{path}: not a readable safetensors file ({error})") from error
    if key not in header:
        raise ValueError(f"{path} has no {key!r} metadata; not {what}")
    try:
        metadata = json.loads(header[key])
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: {key!r} metadata is not JSON ({error})") from error
    if not isinstance(metadata, dict) or metadata.get("format") != file_format:
        found = metadata.get("format") if isinstance(metadata, dict) else metadata
        raise ValueError(f"{path}: format {found!r}, expected {file_format!r}")
    try:
        shapes = dict(shapes_of(metadata))
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"{path}: invalid metadata ({type(error).__name__}: {error})") from error
    for name in sorted(set(shapes) - names):
        raise ValueError(f"{path}: tensor {name!r} is missing")
    for name in sorted(names - set(shapes)):
        raise ValueError(f"{path}: unexpected tensor {name!r}")
    for name, shape in shapes.items():
        value = tensors[name]
        if value.shape != tuple(shape):
            raise ValueError(f"{path}: tensor {name!r} has shape {value.shape}, the metadata "
                             f"implies {tuple(shape)}")
        if not np.issubdtype(value.dtype, np.floating):
            raise ValueError(f"{path}: tensor {name!r} has dtype {value.dtype}, expected float")
        if not np.isfinite(value).all():
            raise ValueError(f"{path}: tensor {name!r} has non-finite values")
    return metadata, tensors


class NPMPDecoder:
    """The frozen decoder MLP (ELU hidden layers, tanh output) in NumPy, batched.

    Each layer's product accumulates in float64 and is rounded to float32. BLAS kernels sum
    in an order that depends on the batch size: float32 sums would differ in the last bit
    between batches (and the physics amplifies that), float64 sums differ far below float32's
    resolution, so a row decodes to the same float32 controls in any batch unless a sum falls
    within ~1e-16 of a float32 rounding boundary: a vector env's batched decode reproduces
    the single env's in practice (``tests/league/test_batch.py``).
    """

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], proprio_mean: np.ndarray,
                 proprio_std: np.ndarray, metadata: Mapping[str, Any]):
        self.layers = [(w.astype(np.float64).T.copy(), b.astype(np.float64)) for w, b in layers]
        self.proprio_mean = proprio_mean.astype(np.float32)
        self.proprio_inv_std = (1.0 / proprio_std).astype(np.float32)
        self.metadata = dict(metadata)
        self.latent_size = int(metadata["latent_size"])
        self.action_size = int(metadata["action_size"])
        self.proprio_keys = tuple(metadata["proprio_keys"])
        self.proprio_sizes = tuple(int(s) for s in metadata["proprio_sizes"])

    @classmethod
    def load(cls, path: str | Path) -> NPMPDecoder:
        """Reads and validates ``decoder.safetensors`` (metadata from its header).

        Every tensor is checked against the metadata (layer shapes, finite values, positive
        ``proprio_std``); errors name the file and the tensor.
        """
        path = Path(path)
        metadata, tensors = read_safetensors(path, "npmp", DECODER_FORMAT, decoder_shapes,
                                            "an NPMP decoder file")
        if not (tensors["proprio_std"] > 0).all():
            raise ValueError(f"{path}: tensor 'proprio_std' must be positive everywhere "
                             f"(min {tensors['proprio_std'].min()})")
        n = len(metadata["hidden"]) + 1
        layers = [(tensors[f"layers.{i}.weight"], tensors[f"layers.{i}.bias"]) for i in range(n)]
        return cls(layers, tensors["proprio_mean"], tensors["proprio_std"], metadata)

    def flatten(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        """Proprioception of one observation dict in the decoder's key order (P,)."""
        return np.concatenate([np.ravel(observation[k]) for k in self.proprio_keys])

    def __call__(self, proprio: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Controls (B, A) in [-1, 1] from proprioception (B, P) and latents (B, Z)."""
        h = np.concatenate([(np.asarray(proprio, np.float32) - self.proprio_mean)
                            * self.proprio_inv_std, np.asarray(z, np.float32)], axis=-1)
        for i, (w, b) in enumerate(self.layers):
            h = (h @ w + b).astype(np.float32)
            if i < len(self.layers) - 1:
                h = np.where(h > 0, h, np.expm1(np.minimum(h, 0.0)))  # ELU
        return np.tanh(h)

    # ------------------------------------------------------------ validation
    def check_env(self, walker_version: str | None, control_timestep: float | None,
                  observation_space: spaces.Space, where: str) -> None:
        """Raises ``ValueError`` when the env does not match the decoder's metadata."""
        meta = self.metadata
        if walker_version is None or control_timestep is None:
            raise ValueError(f"{where}: cannot tell the env's walker version / control timestep; "
                             "pass walker_version= and control_timestep= to the wrapper")
        if str(walker_version) != str(meta["walker_version"]):
            raise ValueError(f"{where}: decoder trained for walker version "
                             f"{meta['walker_version']!r}, env uses {walker_version!r}")
        if abs(float(control_timestep) - float(meta["control_timestep"])) > 1e-9:
            raise ValueError(f"{where}: decoder trained at control timestep "
                             f"{meta['control_timestep']} s, env steps {control_timestep} s")
        if not isinstance(observation_space, spaces.Dict):
            raise ValueError(f"{where}: needs a Dict observation with the proprioception keys "
                             f"(got {type(observation_space).__name__}; disable flattening)")
        for key, size in zip(self.proprio_keys, self.proprio_sizes):
            if key not in observation_space.spaces:
                raise ValueError(f"{where}: observation lacks proprioception key {key!r}")
            got = int(np.prod(observation_space[key].shape))
            if got != size:
                raise ValueError(f"{where}: observation {key!r} has size {got}, decoder "
                                 f"expects {size}")


def shipped_decoder_path(walker_version: str = "2019") -> Path:
    """Path of the decoder shipped for ``walker_version`` (:data:`SHIPPED_DECODERS`)."""
    name = SHIPPED_DECODERS.get(str(walker_version))
    if name is None:
        raise ValueError(f"no NPMP decoder ships for walker version {walker_version!r} (shipped: "
                         f"{sorted(SHIPPED_DECODERS)}); train one with `python -m "
                         "baselines.stage1 all` (docs/stage1.md) and pass its path as decoder=")
    return Path(str(importlib.resources.files("wrappers") / "data" / name))


def resolve_decoder(decoder: str | Path | NPMPDecoder | None, env: Any,
                    walker_version: str | None = None) -> NPMPDecoder:
    """``decoder`` loaded; None: the shipped decoder of the env's (or the given) walker."""
    if isinstance(decoder, NPMPDecoder):
        return decoder
    if decoder is None:
        decoder = shipped_decoder_path(walker_version or env_spec(env)[0] or "2019")
    return NPMPDecoder.load(decoder)


def env_spec(env: Any) -> tuple[str | None, float | None]:
    """(walker version, control timestep) an env declares, or None where it does not.

    Every env of this suite exposes ``walker_version`` and ``control_timestep``.
    """
    base = getattr(env, "unwrapped", env)
    return getattr(base, "walker_version", None), getattr(base, "control_timestep", None)


def _latent_space(decoder: NPMPDecoder) -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, (decoder.latent_size,), np.float32)


class NPMPLatentAction(gym.Wrapper):
    """Gymnasium wrapper: actions become latents z (Box(latent_size)) decoded to 56 controls.

    Args:
      env: a Gymnasium env with a Dict observation containing the decoder's
        proprioception keys and a Box(56) action space (drills, ``HumanoidFootball-v0``).
      decoder: path of ``decoder.safetensors``, a loaded :class:`NPMPDecoder`, or None for
        the decoder shipped for the env's walker version.
      walker_version, control_timestep: override what the env declares.

    ``info["npmp_action"]`` holds the decoded controls of the step.
    """

    def __init__(self, env: gym.Env, decoder: str | Path | NPMPDecoder | None = None,
                 walker_version: str | None = None, control_timestep: float | None = None):
        super().__init__(env)
        self.decoder = resolve_decoder(decoder, env, walker_version)
        version, dt = env_spec(env)
        self.decoder.check_env(walker_version or version, control_timestep or dt,
                               env.observation_space, type(env.unwrapped).__name__)
        if env.action_space.shape != (self.decoder.action_size,):
            raise ValueError(f"env action shape {env.action_space.shape}, decoder outputs "
                             f"({self.decoder.action_size},)")
        self.action_space = _latent_space(self.decoder)
        self._proprio: np.ndarray | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._proprio = self.decoder.flatten(obs)
        return obs, info

    def step(self, action):
        if self._proprio is None:
            raise RuntimeError("call reset() before step()")
        z = np.asarray(action, dtype=np.float32).reshape(1, -1)
        if z.shape[1] != self.decoder.latent_size or not np.isfinite(z).all():
            raise ValueError(f"latent action must be finite with shape "
                             f"({self.decoder.latent_size},), got {np.shape(action)}")
        controls = self.decoder(self._proprio[None], z)[0]
        obs, reward, terminated, truncated, info = self.env.step(controls)
        self._proprio = self.decoder.flatten(obs)
        info = dict(info, npmp_action=controls)
        return obs, reward, terminated, truncated, info


class NPMPLatentActionParallel:
    """PettingZoo ParallelEnv wrapper: every agent acts with a latent; one batched decode per step.

    Wraps ``football_env.parallel_env(...)`` (Dict observations); ``decoder`` as in
    :class:`NPMPLatentAction` (None: the shipped one). Attributes not
    defined here are forwarded to the wrapped env.
    """

    def __init__(self, env: Any, decoder: str | Path | NPMPDecoder | None = None,
                 walker_version: str | None = None, control_timestep: float | None = None):
        self.env = env
        self.decoder = resolve_decoder(decoder, env, walker_version)
        version, dt = env_spec(env)
        for agent in env.possible_agents:
            self.decoder.check_env(walker_version or version, control_timestep or dt,
                                   env.observation_space(agent), f"agent {agent}")
            if env.action_space(agent).shape != (self.decoder.action_size,):
                raise ValueError(f"agent {agent}: action shape {env.action_space(agent).shape}")
        self._space = _latent_space(self.decoder)
        self._proprio: dict[str, np.ndarray] = {}
        self.metadata = env.metadata

    def __getattr__(self, name: str) -> Any:
        if name == "env":
            raise AttributeError(name)
        return getattr(self.env, name)

    def action_space(self, agent: str) -> spaces.Box:
        return self._space

    def observation_space(self, agent: str) -> spaces.Space:
        return self.env.observation_space(agent)

    def _remember(self, observations: Mapping[str, Mapping[str, np.ndarray]]) -> None:
        self._proprio = {a: self.decoder.flatten(o) for a, o in observations.items()}

    def reset(self, seed: int | None = None, options: dict | None = None):
        observations, infos = self.env.reset(seed=seed, options=options)
        self._remember(observations)
        return observations, infos

    def step(self, actions: Mapping[str, np.ndarray]):
        agents = list(actions)
        missing = [a for a in agents if a not in self._proprio]
        if missing:
            raise ValueError(f"no current observation for agents {missing}; call reset()")
        z = np.stack([np.asarray(actions[a], np.float32).reshape(-1) for a in agents])
        if z.shape[1] != self.decoder.latent_size or not np.isfinite(z).all():
            raise ValueError(f"latent actions must be finite with shape "
                             f"({self.decoder.latent_size},)")
        controls = self.decoder(np.stack([self._proprio[a] for a in agents]), z)
        out = self.env.step({a: c for a, c in zip(agents, controls)})
        self._remember(out[0])
        return out
