"""The policy registry: what can play a football agent, by name or by file.

``resolve_policy(spec, env, agent)`` returns a callable ``policy(observation) -> action`` with
``reset()`` for one agent of a football env. ``spec`` is

* ``"random"``: uniform random actions (the paper's weakest evaluator, appendix
  "Evaluators");
* a scripted bot name (``football_env.bots``: ``chaser``, ``chaser_shooter``, ``defender``;
  BoxHead walker only);
* a trained team shipped with the package (``SHIPPED``: ``league_boxhead``), an exported
  policy in ``football_env/data``;
* a path to an exported policy (``NAME.json`` + ``NAME.safetensors``), loaded in NumPy with
  ``baselines.policy.load_policy`` (imported only then; no torch needed). A policy that acts
  in the NPMP latent space (paper Sec. 3.2; 60-d motor intentions) plays an env of joint
  controls through the decoder its file names (:class:`DecodedPolicy`), and an env that
  already takes latents (``wrappers.NPMPLatentActionParallel``) directly.

Used by the main command (``python -m football_env --home ... --away ...``) and the league's
evaluator pool.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from football_env import bots


class Policy(Protocol):
    """One agent's policy: ``policy(observation) -> action``; ``reset()`` at every episode."""

    def __call__(self, observation: Any) -> np.ndarray: ...

    def reset(self) -> None: ...


class RandomPolicy:
    """Uniform random actions in the agent's action space (seeded)."""

    def __init__(self, action_space: Any, seed: int | None = None):
        self.action_space = action_space
        self._rng = np.random.default_rng(seed)

    def __call__(self, observation: Any) -> np.ndarray:
        low, high = self.action_space.low, self.action_space.high
        return self._rng.uniform(low, high).astype(self.action_space.dtype)

    def reset(self) -> None:
        """Random actions keep no episode state."""

    def __repr__(self) -> str:
        return "RandomPolicy()"


#: Registered policy names and what they are (bots play the BoxHead only).
POLICIES: dict[str, str] = {
    "random": "uniform random actions (any walker; humanoids collapse within seconds)",
    "chaser": "scripted BoxHead bot: drives at the ball and through it",
    "chaser_shooter": "scripted BoxHead bot: gets behind the ball and drives it at the goal",
    "defender": "scripted BoxHead bot: guards its goal, clears the ball when it comes close",
    "league_boxhead": "trained BoxHead 1v1 player: the top agent of a Stage 3 league run "
                      "(package data; provenance in its JSON, results in docs/league.md)",
}
_DATA = Path(__file__).parent / "data"
#: Registered names that are exported policies shipped in ``football_env/data``: every
#: ``NAME.json`` + ``NAME.safetensors`` pair there (a player shipped later, e.g. a trained
#: humanoid team, is registered by adding its files; its JSON ``description`` describes it).
SHIPPED = tuple(sorted(p.stem for p in _DATA.glob("*.json")
                       if p.with_suffix(".safetensors").is_file()))
for _name in SHIPPED:
    if _name not in POLICIES:
        try:
            _description = json.loads((_DATA / f"{_name}.json").read_text()).get("description")
        except (OSError, ValueError, AttributeError):
            _description = None
        POLICIES[_name] = str(_description or "trained player shipped with the package")


def shipped_policy_path(name: str) -> Path:
    """The JSON file of shipped policy ``name`` (its weights lie beside it)."""
    if name not in SHIPPED:
        raise ValueError(f"no shipped policy {name!r}; shipped: {list(SHIPPED)}")
    return _DATA / f"{name}.json"


def shipped_policy_fits(name: str, walker: str, team_size: int) -> bool:
    """Whether shipped policy ``name`` plays ``walker`` in teams of ``team_size`` (from its
    metadata; False when the package lacks its file)."""
    path = shipped_policy_path(name)
    if not path.exists():
        return False
    meta = json.loads(path.read_text())
    return meta.get("walker") == walker and int(meta.get("team_size", team_size)) == team_size


class DecodedPolicy:
    """A latent-space policy playing joint controls: ``policy(observation)`` is the latent
    ``z_t``, decoded with the observation's proprioception by the policy's NPMP decoder."""

    def __init__(self, policy: Any) -> None:
        self.policy = policy
        self.metadata = getattr(policy, "metadata", {})

    def __call__(self, observation: Any) -> np.ndarray:
        return self.policy.decode(self.policy(observation), observation)

    def reset(self) -> None:
        self.policy.reset()

    def __repr__(self) -> str:
        return f"DecodedPolicy({getattr(self.policy, 'name', self.policy)!r})"


def _walker_of(env: Any) -> str | None:
    config = getattr(env, "config", None) or {}
    return config.get("walker")


def load_policy_file(path: str | Path) -> Policy:
    """An exported policy (``.json`` + ``.safetensors``) via ``baselines.policy.load_policy``."""
    try:
        module = importlib.import_module("baselines.policy")
    except ModuleNotFoundError as error:
        raise ModuleNotFoundError(
            f"policy file {str(path)!r} needs baselines.policy (the exported-policy loader), "
            "which this installation lacks; install humanoid-football with its baselines "
            'and the npmp extra: pip install "humanoid-football[npmp]"') from error
    return module.load_policy(path)


def is_policy_file(spec: str) -> bool:
    """True when ``spec`` names an exported policy file (with or without its suffix)."""
    path = Path(spec)
    if path.suffix in (".json", ".safetensors"):
        return True
    return path.with_suffix(".json").exists() and path.with_suffix(".safetensors").exists()


def resolve_policy(spec: str, env: Any, agent: str, seed: int | None = None) -> Policy:
    """The policy ``spec`` (a registered name or an exported policy file) for ``agent``.

    Raises ``ValueError`` for unknown names and for bots asked to play a humanoid, and
    ``FileNotFoundError`` for a policy file that does not exist.
    """
    if spec == "random":
        return RandomPolicy(env.action_space(agent), seed)
    if spec in bots.BOTS:
        walker = _walker_of(env)
        if walker not in (None, "boxhead"):
            raise ValueError(f"{spec!r} is a scripted BoxHead bot; the env's walker is "
                             f"{walker!r} (use walker='boxhead', or 'random' or a policy file)")
        return bots.make_bot(spec, env.action_space(agent), seed=seed)
    if spec in SHIPPED:
        spec = str(shipped_policy_path(spec))
    if is_policy_file(spec):
        stem = Path(spec).with_suffix("")
        if not stem.with_suffix(".json").exists():
            raise FileNotFoundError(f"policy file {str(stem.with_suffix('.json'))!r} not found")
        policy = load_policy_file(stem.with_suffix(".json"))
        return _check_policy_fits(policy, env, agent, spec)
    raise ValueError(f"unknown policy {spec!r}: expected one of {sorted(POLICIES)} or the "
                     "path of an exported policy (NAME.json next to NAME.safetensors)")


def _check_policy_fits(policy: Any, env: Any, agent: str, spec: str) -> Policy:
    """Compares an exported policy's metadata (if it has any) with the env; returns the policy
    to play (a latent policy on joint controls: decoded, :class:`DecodedPolicy`)."""
    metadata = getattr(policy, "metadata", None) or {}
    walker = _walker_of(env)
    if walker and metadata.get("walker") not in (None, walker):
        raise ValueError(f"policy {spec!r} plays the {metadata['walker']!r} walker; the env's "
                         f"walker is {walker!r} (pass --walker {metadata['walker']})")
    team_size = (getattr(env, "config", None) or {}).get("team_size")
    if team_size is not None and metadata.get("team_size") not in (None, team_size):
        raise ValueError(f"policy {spec!r} was trained in teams of {metadata['team_size']}; "
                         f"the env's team_size is {team_size} (its observations differ)")
    size = metadata.get("action_size")
    shape = tuple(env.action_space(agent).shape)
    if size is None or (int(size),) == shape:
        return policy
    if metadata.get("action_space") == "npmp_latent" and metadata.get("decoder"):
        decoder = policy.decoder  # found and hash-checked (baselines.policy.decoders)
        version = getattr(getattr(env, "unwrapped", env), "walker_version", None)
        if (decoder.action_size,) != shape:
            raise ValueError(f"policy {spec!r} decodes its latents to {decoder.action_size} "
                             f"controls; {agent} takes {shape}")
        if version is not None and str(version) != str(decoder.metadata["walker_version"]):
            raise ValueError(f"policy {spec!r} acts through a decoder of the "
                             f"{decoder.metadata['walker_version']} humanoid; the env's is "
                             f"{version} (pass --walker-version "
                             f"{decoder.metadata['walker_version']})")
        return DecodedPolicy(policy)
    raise ValueError(f"policy {spec!r} outputs {size} actions; {agent} takes {shape}")


def team_policies(specs: str, env: Any, team: str, seed: int | None = None
                  ) -> dict[str, Policy]:
    """Policies for every player of ``team`` ("home" / "away") from a comma-separated list
    of specs, used in player order and repeated when shorter than the team."""
    names = [s.strip() for s in specs.split(",") if s.strip()]
    if not names:
        raise ValueError(f"no policy given for the {team} team")
    agents = [a for a in env.possible_agents if a.startswith(f"{team}_")]
    seeds = np.random.SeedSequence(seed).spawn(len(agents))
    return {agent: resolve_policy(names[i % len(names)], env, agent,
                                  seed=int(seeds[i].generate_state(1)[0]))
            for i, agent in enumerate(agents)}


