"""Stage 2 end to end, per drill: population -> best expert -> distilled prior (paper Sec. 3.3).

Workdir layout (every file written atomically; rerunning the same command resumes)::

    DIR/<drill>/population.json        round, fitness history, theta^h, PBT events
    DIR/<drill>/member_<i>/checkpoint.pt   MPO checkpoint of member i
    DIR/<drill>/expert.safetensors|.json   the best expert, exported (baselines.policy)
    DIR/priors/<drill>.safetensors|.json   the drill prior (baselines.stage2.priors)
    DIR/stage2.json                     summary: fitness, losses, files
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
from gymnasium import spaces

from baselines.common.files import jsonable, remove_stale_temporaries, write_json
from baselines.common.progress import progress
from baselines.policy import export_policy
from baselines.stage2.config import DRILL_IDS, Stage2Config
from baselines.stage2.distill import collect, distill
from baselines.stage2.population import Population
from baselines.stage2.priors import ROLE, file_sha256, prior_path, read_prior_metadata


def make_drill_env(drill: str, config: Stage2Config, decoder: str | Path | None) -> gym.Env:
    """The drill as the experts see it: through the NPMP decoder, or raw actions without one."""
    import drills  # noqa: F401  (registers the drill ids)

    env = gym.make(DRILL_IDS[drill], walker=config.walker, **config.env_overrides)
    if decoder is None:
        return env
    from wrappers import NPMPLatentAction

    return NPMPLatentAction(env, decoder)


def run_drill(drill: str, config: Stage2Config, workdir: Path, decoder: str | Path | None,
              decoder_sha: str | None, log: Callable[[str], None]) -> dict[str, Any]:
    """Trains (or resumes) the drill's population, exports the best expert, distills its prior."""
    from drills import prior_observation_keys

    folder = workdir / drill
    env = make_drill_env(drill, config, decoder)
    mpo, pop_config = config.drill_setup(drill)
    population = Population(env, mpo, pop_config, folder, seed=config.seed,
                            log=lambda m: log(f"{drill}: {m}"))
    while not population.done:
        population.run_round()
    best, fitness = population.best()
    expert = population.members[best]
    walker = dict(walker=config.walker, walker_version=env.unwrapped.walker_version)
    expert_path = export_policy(folder / "expert", expert, env.action_space, **walker,
                                decoder=decoder, critic=True,
                                provenance={"stage": 2, "drill": drill, "member": best,
                                            "run": str(workdir.resolve())},
                                metadata={"role": "drill_expert", "drill": drill,
                                          "fitness": fitness, "decoder_sha256": decoder_sha})
    out = prior_path(workdir, drill)
    if out.exists() and _up_to_date(out, decoder_sha, fitness):
        log(f"{drill}: prior {out} is up to date")
        meta = read_prior_metadata(out)
        return {"drill": drill, "expert_fitness": fitness, "prior": str(out),
                "distillation_loss": meta["distillation_loss"], "expert": str(expert_path),
                **population.summary()}
    keys = prior_observation_keys(env)
    data = collect(expert, env, keys, config.distill.episodes, seed=2_000_000 + config.seed)
    prior_space = spaces.Dict({k: env.observation_space[k] for k in keys})
    prior, loss, losses = distill(data, prior_space, expert.learner.bounded, config.distill)
    export_policy(out, prior, env.action_space, **walker, decoder=decoder,
                  provenance={"stage": 2, "drill": drill, "distilled_from": str(expert_path)},
                  metadata={"role": ROLE, "drill": drill, "decoder_sha256": decoder_sha,
                            "distillation_loss": loss, "distillation_losses": losses,
                            "expert_fitness": fitness, "distillation_states": len(data)})
    log(f"{drill}: best expert {best} fitness {fitness:.3f}; prior KL {loss:.4f} "
        f"(seeds {', '.join(f'{x:.4f}' for x in losses)}) -> {out}")
    return {"drill": drill, "expert_fitness": fitness, "prior": str(out),
            "distillation_loss": loss, "expert": str(expert_path), **population.summary()}


def _up_to_date(path: Path, decoder_sha: str | None, fitness: float) -> bool:
    try:
        meta = read_prior_metadata(path)
    except (OSError, ValueError):
        return False
    return meta.get("decoder_sha256") == decoder_sha and meta.get("expert_fitness") == fitness


def run_stage2(config: Stage2Config, workdir: str | Path, decoder: str | Path | None,
               show_progress: bool = True,
               log: Callable[[str], None] = print) -> dict[str, Any]:
    """Runs every drill of ``config`` in ``workdir``; returns (and writes) the summary."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(workdir)
    if config.walker != "boxhead" and decoder is None:
        from wrappers.npmp import shipped_decoder_path

        decoder = shipped_decoder_path("2019")  # the drills' body; --decoder picks another
    if config.walker == "boxhead" and decoder is not None:
        raise ValueError("BoxHead has no NPMP decoder (3 raw actions); omit --decoder")
    if decoder is not None and not Path(decoder).exists():
        raise FileNotFoundError(f"decoder {decoder} not found (python -m baselines.stage1 "
                                "distill writes npmp/decoder.safetensors)")
    decoder_sha = file_sha256(decoder) if decoder is not None else None
    results = []
    for drill in progress(config.drills, desc="stage2", unit="drill",
                          disable=not show_progress):
        results.append(run_drill(drill, config, workdir, decoder, decoder_sha, log))
    summary = {"walker": config.walker, "decoder": None if decoder is None else str(decoder),
               "decoder_sha256": decoder_sha, "config": jsonable(config.to_dict()),
               "drills": results}
    write_json(workdir / "stage2.json", summary)
    return summary
