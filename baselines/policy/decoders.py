"""The NPMP decoder a latent-space policy acts through: recorded by name and hash, found again.

A policy trained in the NPMP latent space (``action_space: "npmp_latent"``, paper Sec. 3.2)
acts only together with the frozen Stage 1 decoder it was trained through. Its policy file
records that decoder (``decoder_reference``)::

    "decoder": {"name": "npmp_decoder_2019", "sha256": "...", "latent_size": 60,
                "action_size": 56, "walker_version": "2019", "path": "../npmp/decoder.safetensors"}

``find_decoder(reference, policy_file, decoder=None)`` loads it back, checking the hash:
the ``decoder`` given (a path), else the decoder shipped in ``wrappers/data`` under that name,
else a file of that name beside the policy file, else the recorded ``path`` (relative to the
policy file's folder, so a shared file names no one's home directory; absent for shipped
decoders). A decoder with another hash is refused (a latent means nothing in another decoder's
space).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from baselines.common.files import file_sha256


def decoder_reference(path: str | Path) -> dict[str, Any]:
    """What a policy file records of the decoder file at ``path`` (its ``path`` absolute here;
    :func:`relative_reference` makes it relative to the policy file when one is written)."""
    from wrappers import NPMPDecoder

    path = Path(path).resolve()
    decoder = NPMPDecoder.load(path)
    return {"name": path.stem, "sha256": file_sha256(path),
            "latent_size": decoder.latent_size, "action_size": decoder.action_size,
            "walker_version": str(decoder.metadata.get("walker_version")), "path": str(path)}


def relative_reference(reference: Mapping[str, Any], policy_file: str | Path) -> dict[str, Any]:
    """``reference`` as written into ``policy_file``: ``path`` relative to its folder, or
    dropped for a decoder shipped in ``wrappers/data`` (found by name)."""
    import os

    out = dict(reference)
    recorded = out.pop("path", None)
    if recorded and Path(str(recorded)).is_absolute():
        shipped = _candidates({"name": out["name"]}, Path(policy_file))[0]
        if not (shipped.is_file() and file_sha256(shipped) == out["sha256"]):
            folder = Path(policy_file).resolve().parent
            out["path"] = os.path.relpath(str(recorded), str(folder))
    elif recorded:
        out["path"] = str(recorded)
    return out


def check_reference(reference: Any, where: str, latent_size: int) -> None:
    """The recorded reference is well formed and its latent size is the policy's."""
    if not isinstance(reference, Mapping) or not all(
            isinstance(reference.get(k), str) for k in ("name", "sha256")):
        raise ValueError(f"{where}: 'decoder' must be an object with string 'name' and "
                         f"'sha256', got {reference!r}")
    if reference.get("latent_size", latent_size) != latent_size:
        raise ValueError(f"{where}: decoder latent_size {reference.get('latent_size')!r} is not "
                         f"the policy's action_size {latent_size}")


def _candidates(reference: Mapping[str, Any], policy_file: Path) -> list[Path]:
    import importlib.resources

    name = Path(str(reference["name"])).name  # a name, never a path out of its folder
    shipped = Path(str(importlib.resources.files("wrappers") / "data" / f"{name}.safetensors"))
    out = [shipped, policy_file.parent / f"{name}.safetensors"]
    if reference.get("path"):
        out.append(policy_file.parent / str(reference["path"]))  # an absolute one stays absolute
    return out


def find_decoder(reference: Mapping[str, Any], policy_file: str | Path,
                 decoder: str | Path | None = None) -> Any:
    """The ``wrappers.NPMPDecoder`` of ``reference`` (module docstring); ``ValueError`` naming
    the policy file, the decoder and the hash when none is found or the hash differs."""
    from wrappers import NPMPDecoder

    where = str(policy_file)
    want = str(reference["sha256"])
    if decoder is not None:
        got = file_sha256(decoder)
        if got != want:
            raise ValueError(f"{where}: acts through decoder {reference['name']!r} (sha256 "
                             f"{want[:12]}...), but {decoder} has sha256 {got[:12]}...")
        return NPMPDecoder.load(decoder)
    for path in _candidates(reference, Path(policy_file)):
        if path.is_file() and file_sha256(path) == want:
            return NPMPDecoder.load(path)
    raise ValueError(f"{where}: acts through NPMP decoder {reference['name']!r} (sha256 "
                     f"{want[:12]}...), found neither shipped, beside the file nor at "
                     f"{reference.get('path')!r}; pass its file (decoder=PATH)")
