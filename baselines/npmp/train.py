"""Distillation of expert rollouts into the NPMP (paper, Section 3.2, Eq. "ELBO").

Windows of ``cfg.window`` consecutive steps are sampled uniformly over all
training steps (shorter rollouts are padded and masked); the encoder is
unrolled over each window from z_{-1} ~ N(0, I). Rollouts of held-out snippets
(``holdout_snippets``) are excluded. Checkpoints (``npmp.pt``: model, optimiser,
step, configuration) are written atomically every ``checkpoint_every`` steps
and training resumes from them; the decoder is exported at the end.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch

from baselines.common.files import atomic_path, remove_stale_temporaries
from baselines.npmp.config import NPMPConfig
from baselines.npmp.data import Rollout
from baselines.npmp.export import decoder_metadata, save_decoder
from baselines.npmp.model import NPMP


def holdout_snippets(names: list[str], fraction: float, seed: int = 0) -> list[str]:
    """Snippets held out of distillation: ``fraction`` of them, at least one when two or more."""
    names = sorted(set(names))
    if len(names) < 2 or fraction <= 0:
        return []
    k = min(len(names) - 1, max(1, int(round(fraction * len(names)))))
    return sorted(np.random.default_rng(seed).choice(names, k, replace=False).tolist())


class WindowSampler:
    """Uniform (B, W) windows over rollouts, padded with a mask."""

    def __init__(self, rollouts: list[Rollout], window: int, rng: np.random.Generator):
        if not rollouts:
            raise ValueError("no rollouts to train on")
        self.rollouts, self.window, self.rng = rollouts, window, rng
        self.index = np.array(
            [(i, t) for i, r in enumerate(rollouts) for t in range(len(r.action))])

    def sample(self, batch: int) -> dict[str, torch.Tensor]:
        picks = self.index[self.rng.integers(len(self.index), size=batch)]
        r0 = self.rollouts[0]
        out = {n: np.zeros((batch, self.window, getattr(r0, n).shape[1]), np.float32)
               for n in ("proprio", "reference", "action")}
        mask = np.zeros((batch, self.window), np.float32)
        for b, (i, t) in enumerate(picks):
            r = self.rollouts[i]
            n = min(self.window, len(r.action) - t)
            for name in out:
                out[name][b, :n] = getattr(r, name)[t:t + n]
            mask[b, :n] = 1.0
        tensors = {k: torch.from_numpy(v) for k, v in out.items()}
        tensors["mask"] = torch.from_numpy(mask)
        return tensors


def build_model(attrs: dict, action_dim: int, cfg: NPMPConfig) -> NPMP:
    return NPMP(sum(attrs["proprio_sizes"]), int(attrs["reference_dim"]), action_dim,
                cfg.latent_size, cfg.encoder_hidden, cfg.decoder_hidden, cfg.ar_alpha)


def load_npmp(path: str | Path) -> tuple[NPMP, dict]:
    """The trained NPMP of a checkpoint (``weights_only`` load) and its stored metadata."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        meta = json.loads(state["meta"])
    except Exception as error:
        raise ValueError(f"{path}: not a readable NPMP checkpoint ({error})") from error
    cfg = NPMPConfig(**{k: tuple(v) if isinstance(v, list) else v
                        for k, v in meta["config"].items()})
    model = build_model(meta["attrs"], meta["action_dim"], cfg)
    model.load_state_dict(state["model"])
    return model, meta


def distill(rollouts: list[Rollout], attrs: dict, cfg: NPMPConfig, out_dir: str | Path,
            seed: int = 0, provenance: dict | None = None) -> tuple[NPMP, list[dict]]:
    """Trains (or resumes) the NPMP; writes ``npmp.pt``, ``decoder.safetensors``/``.json``.

    ``provenance`` (clips, configuration, command, code version) goes into the decoder's
    metadata unchanged.
    """
    from baselines.common.progress import progress

    torch.manual_seed(seed)
    out_dir = Path(out_dir)
    remove_stale_temporaries(out_dir)
    ckpt = out_dir / "npmp.pt"
    action_dim = rollouts[0].action.shape[1]
    json_attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in attrs.items()}
    meta = {"attrs": json_attrs, "action_dim": action_dim,
            "config": {k: list(v) if isinstance(v, tuple) else v
                       for k, v in cfg.__dict__.items()}}
    model = build_model(attrs, action_dim, cfg)
    optimiser = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate)
    step, history = 0, []
    if ckpt.exists():
        state = torch.load(ckpt, map_location="cpu", weights_only=True)
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        step, history = int(state["step"]), json.loads(state["history"])
    else:
        model.set_normalisation(torch.from_numpy(np.concatenate([r.proprio for r in rollouts])),
                                torch.from_numpy(np.concatenate([r.reference for r in rollouts])))
    sampler = WindowSampler(rollouts, cfg.window, np.random.default_rng(seed + step))

    def save() -> None:
        state = {"model": model.state_dict(), "optimiser": optimiser.state_dict(), "step": step,
                 "history": json.dumps(history), "meta": json.dumps(meta)}
        with atomic_path(ckpt) as tmp:
            torch.save(state, tmp)

    with progress(total=cfg.steps, initial=step, desc="distill", unit="step") as bar:
        while step < cfg.steps:
            batch = sampler.sample(cfg.batch_size)
            loss, stats = model.loss(batch["proprio"], batch["reference"], batch["action"],
                                     batch["mask"], cfg.beta)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            step += 1
            bar.update(1)
            bar.set_postfix(recon=f"{stats['recon']:.3f}", kl=f"{stats['kl']:.2f}")
            if step % max(1, cfg.checkpoint_every // 10) == 0 or step == cfg.steps:
                history.append({"step": step, **stats})
            if step % cfg.checkpoint_every == 0:
                save()
    save()
    meta_decoder = decoder_metadata(model, attrs["proprio_keys"], attrs["proprio_sizes"],
                                    str(attrs["walker_version"]), float(attrs["control_timestep"]))
    meta_decoder["steps"] = step  # the training steps of these weights
    if provenance is not None:
        meta_decoder["provenance"] = provenance
    save_decoder(model, out_dir / "decoder.safetensors", meta_decoder)
    return model, history
