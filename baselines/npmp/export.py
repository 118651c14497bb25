"""Saving the NPMP decoder in a safe format (safetensors + JSON metadata).

``decoder.safetensors`` holds ``layers.<i>.weight`` / ``layers.<i>.bias`` of the
decoder MLP (ELU between layers, tanh on the output) and ``proprio_mean`` /
``proprio_std`` (x_norm = (x - mean) / std); its header metadata key ``npmp``
holds the JSON also written next to it as ``decoder.json``:
``format``, ``latent_size``, ``action_size``, ``proprio_keys``, ``proprio_sizes``,
``hidden``, ``activation``, ``output``, ``walker_version``, ``control_timestep``,
``ar_alpha``, ``normalisation``, ``steps`` (training steps of the weights) and, from
``python -m baselines.stage1 distill``,
``provenance`` (``clips``, ``held_out``, ``config``, ``command``, ``code_version``, and
``evaluation`` once ``stage1 ship`` packaged it). ``wrappers.NPMPLatentAction`` loads it
without torch.
"""

from __future__ import annotations

import json
from pathlib import Path

from baselines.common.files import atomic_path
from baselines.npmp.model import NPMP

DECODER_FORMAT = "humanoid-football/npmp-decoder/1"


def decoder_metadata(model: NPMP, proprio_keys: list[str], proprio_sizes: list[int],
                     walker_version: str, control_timestep: float) -> dict:
    linears = [m for m in model.decoder if hasattr(m, "weight")]
    return {
        "format": DECODER_FORMAT, "latent_size": model.latent_size,
        "action_size": int(linears[-1].out_features), "proprio_keys": list(proprio_keys),
        "proprio_sizes": [int(s) for s in proprio_sizes],
        "hidden": [int(m.out_features) for m in linears[:-1]], "activation": "elu",
        "output": "tanh", "walker_version": str(walker_version),
        "control_timestep": float(control_timestep), "ar_alpha": float(model.ar_alpha),
        "normalisation": "input = concat((proprio - proprio_mean) / proprio_std, z)",
    }


def save_decoder(model: NPMP, path: str | Path, metadata: dict) -> None:
    """Writes ``path`` (.safetensors) and ``path`` with suffix .json, atomically.

    Refuses non-finite tensors; ``wrappers.NPMPDecoder.load`` validates the file on reading.
    """
    import torch
    from safetensors.torch import save_file

    path = Path(path)
    linears = [m for m in model.decoder if hasattr(m, "weight")]
    tensors = {}
    for i, layer in enumerate(linears):
        tensors[f"layers.{i}.weight"] = layer.weight.detach().cpu().contiguous()
        tensors[f"layers.{i}.bias"] = layer.bias.detach().cpu().contiguous()
    tensors["proprio_mean"] = model.proprio_mean.detach().cpu().contiguous()
    tensors["proprio_std"] = model.proprio_std.detach().cpu().contiguous()
    for name, value in tensors.items():
        if not torch.isfinite(value).all():
            raise ValueError(f"decoder for {path}: tensor {name!r} has non-finite values")
    if not (tensors["proprio_std"] > 0).all():
        raise ValueError(f"decoder for {path}: tensor 'proprio_std' must be positive")
    text = json.dumps(metadata, indent=2)
    with atomic_path(path) as tmp:
        save_file(tensors, str(tmp), metadata={"npmp": text})
    with atomic_path(path.with_suffix(".json")) as tmp:
        tmp.write_text(text)
