"""Download CMU motion-capture clips (ASF skeletons, AMC motions) from the database's site.

The CMU Graphics Lab Motion Capture Database serves every trial at
``http://mocap.cs.cmu.edu/subjects/SS/SS_NN.amc`` and the subject's skeleton at
``.../subjects/SS/SS.asf``. Each file is fetched once (kept if already there), written
atomically, and verified by parsing it (``baselines.mocap.asf_amc``) before it is kept;
``convert_clips`` then maps the clips onto the CMU humanoid to check they convert.

The database asks (http://mocap.cs.cmu.edu) that users acknowledge it: see ``ATTRIBUTION``,
written next to the clips as ``ATTRIBUTION.txt``. It also asks not to be crawled: fetch named
clips (``CLIP_LISTS``), not the whole site; its FAQ links a zip of every ASF/AMC file.
"""

from __future__ import annotations

import re
import shutil
import urllib.error
import urllib.request
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from baselines.common.files import atomic_path, remove_stale_temporaries
from baselines.mocap.asf_amc import parse_amc, parse_asf
from baselines.mocap.paths import SHIPPED_CLIPS

#: Where the CMU database serves ``subjects/SS/SS_NN.amc`` and ``subjects/SS/SS.asf``.
CMU_BASE_URL = "http://mocap.cs.cmu.edu/subjects"
#: The acknowledgement the CMU database asks for.
ATTRIBUTION = ("The data used in this project was obtained from mocap.cs.cmu.edu.\n"
               "The database was created with funding from NSF EIA-0196217.\n")

#: The football set: 104 trials (298 s) and their descriptions in the CMU index: walks, veers
#: and 90-degree turns, runs and jogs, slow walks that stop, jumps, soccer kicks and a get-up
#: (subjects 02, 07, 09, 10, 11, 16, 35, 69, 140, 143). It holds the 11 ``dev`` clips the shipped
#: decoder (``wrappers/data``, ``--preset recipe``) was trained on and the 31 of the ``football``
#: preset (``baselines.stage1.config.FOOTBALL_RECIPE_CLIPS``).
FOOTBALL_CLIPS: dict[str, str] = {
    "02_01": "walk", "02_02": "walk", "02_03": "run/jog", "07_01": "walk", "07_02": "walk",
    "07_03": "walk", "07_04": "slow walk", "07_05": "slow walk", "07_06": "walk", "07_07": "walk",
    "07_08": "walk", "07_09": "walk", "07_10": "walk", "07_11": "walk", "07_12": "brisk walk",
    "09_01": "run", "09_02": "run", "09_03": "run", "09_04": "run", "09_05": "run",
    "09_06": "run", "09_07": "run", "09_08": "run", "09_09": "run", "09_10": "run",
    "09_11": "run", "10_01": "kick soccer ball", "10_02": "kick soccer ball",
    "10_03": "kick soccer ball", "10_04": "walk", "10_05": "kick soccer ball",
    "10_06": "kick soccer ball", "11_01": "kick soccer ball", "16_01": "jump", "16_02": "jump",
    "16_11": "walk, veer left", "16_12": "walk, veer left", "16_13": "walk, veer right",
    "16_14": "walk, veer right", "16_15": "walk", "16_16": "walk",
    "16_17": "walk, 90-degree left turn", "16_18": "walk, 90-degree left turn",
    "16_19": "walk, 90-degree right turn", "16_20": "walk, 90-degree right turn", "16_21": "walk",
    "16_22": "walk", "16_23": "walk, veer left", "16_24": "walk, veer left",
    "16_25": "walk, veer right", "16_26": "walk, veer right",
    "16_27": "walk, 90-degree left turn", "16_28": "walk, 90-degree left turn",
    "16_29": "walk, 90-degree right turn", "16_30": "walk, 90-degree right turn", "16_31": "walk",
    "16_32": "walk", "16_33": "slow walk, stop", "16_34": "slow walk, stop", "16_35": "run/jog",
    "16_36": "run/jog", "16_45": "run/jog", "16_46": "run/jog", "16_47": "walk", "16_55": "run",
    "16_56": "run/jog", "16_58": "walk", "35_01": "walk", "35_02": "walk", "35_03": "walk",
    "35_04": "walk", "35_05": "walk", "35_06": "walk", "35_07": "walk", "35_08": "walk",
    "35_09": "walk", "35_10": "walk", "35_11": "walk", "35_12": "walk", "35_13": "walk",
    "35_14": "walk", "35_15": "walk", "35_16": "walk", "35_17": "run/jog", "35_18": "run/jog",
    "35_19": "run/jog", "35_20": "run/jog", "35_21": "run/jog", "35_22": "run/jog",
    "35_23": "run/jog", "35_24": "run/jog", "35_25": "run/jog", "35_26": "run/jog",
    "35_28": "walk", "35_29": "walk", "35_30": "walk", "35_31": "walk", "35_32": "walk",
    "35_33": "walk", "35_34": "walk", "69_01": "walk forward", "140_03": "get up laying on side",
    "143_01": "run", "143_42": "run",
}
#: Named clip lists of ``--list``; ``dev``: the clips the project's tests use; ``tiny``: the two
#: ``--tiny`` trains on (the package ships them, ``baselines.mocap.paths.SHIPPED_CLIPS``).
CLIP_LISTS: dict[str, tuple[str, ...]] = {
    "football": tuple(FOOTBALL_CLIPS),
    "tiny": SHIPPED_CLIPS,
    "dev": ("02_01", "02_02", "02_03", "10_01", "10_02", "10_03", "10_05", "10_06", "11_01",
            "35_01", "140_03"),
}
_CLIP_NAME = re.compile(r"^(\d{1,3})_(\d{1,3})$")


def subject_of(clip: str) -> str:
    """``"02"`` of ``"02_01"``; raises ``ValueError`` for a name that is not ``SS_NN``."""
    match = _CLIP_NAME.match(clip)
    if match is None:
        raise ValueError(f"clip name {clip!r} is not of the CMU form SUBJECT_TRIAL (e.g. 02_01)")
    return match.group(1)


def clip_urls(clip: str, base_url: str = CMU_BASE_URL) -> tuple[str, str]:
    """(skeleton URL, motion URL) of a CMU trial."""
    subject = subject_of(clip)
    root = f"{base_url.rstrip('/')}/{subject}"
    return f"{root}/{subject}.asf", f"{root}/{clip}.amc"


def _fetch(url: str, path: Path, timeout: float) -> None:
    """Downloads ``url`` to ``path`` atomically; errors say what failed and how to fix it."""
    try:
        with atomic_path(path) as tmp, urllib.request.urlopen(url, timeout=timeout) as response:
            with open(tmp, "wb") as out:
                shutil.copyfileobj(response, out)
            _verify(tmp, path)
    except urllib.error.HTTPError as error:
        raise FileNotFoundError(f"{url}: HTTP {error.code} {error.reason}; check the clip name "
                                "against the CMU index (mocap.cs.cmu.edu)") from error
    except (urllib.error.URLError, TimeoutError, OSError) as error:
        raise ConnectionError(f"could not download {url} ({error}); check the connection, or "
                              f"download the file by hand into {path.parent}") from error


def _verify(tmp: Path, target: Path) -> None:
    """Parses a downloaded ASF (or AMC, against its ASF next to it) before it is kept."""
    try:
        if target.suffix == ".asf":
            parse_asf(tmp)
        else:
            skeleton = parse_asf(target.parent / f"{subject_of(target.stem)}.asf")
            if parse_amc(tmp, skeleton).num_frames < 2:
                raise ValueError("fewer than 2 frames")
    except (ValueError, KeyError, IndexError) as error:
        raise ValueError(f"downloaded {target.name} is not a valid CMU "
                         f"{target.suffix[1:].upper()} file ({error})") from error


def download_clips(clips: Iterable[str], out_dir: str | Path, base_url: str = CMU_BASE_URL,
                   timeout: float = 60.0) -> list[Path]:
    """Fetches (or keeps) ``SS.asf`` and ``SS_NN.amc`` of every clip into ``out_dir``.

    Returns the AMC paths. Files already in ``out_dir`` are parsed, not fetched again.
    Writes ``ATTRIBUTION.txt``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out, recursive=False)
    paths = []
    for clip in dict.fromkeys(clips):
        asf_url, amc_url = clip_urls(clip, base_url)
        asf, amc = out / asf_url.rsplit("/", 1)[1], out / f"{clip}.amc"
        for url, path in ((asf_url, asf), (amc_url, amc)):
            if not path.exists():
                _fetch(url, path, timeout)
        paths.append(amc)
    with atomic_path(out / "ATTRIBUTION.txt") as tmp:
        tmp.write_text(ATTRIBUTION)
    return paths


def convert_clips(amc_paths: Sequence[Path], walker_version: str = "2019",
                  control_timestep: float = 0.03, out_path: Path | None = None) -> list:
    """Converts AMC files onto the CMU humanoid (``load_amc_clip``); optionally saves them."""
    from baselines.mocap.clip import save_clips
    from baselines.mocap.cmu import load_amc_clip
    from baselines.mocap.humanoid import HumanoidKinematics
    from football_env.scene import Scene

    kin = HumanoidKinematics(Scene(1, 0, walker_version=walker_version,
                                   control_timestep=control_timestep))
    clips = []
    for amc in amc_paths:
        asf = amc.parent / f"{subject_of(amc.stem)}.asf"
        clip = load_amc_clip(asf, amc, kin)
        if not (np.isfinite(clip.qpos).all() and np.isfinite(clip.qvel).all()):
            raise ValueError(f"{amc}: conversion to the {walker_version} humanoid produced "
                             "non-finite values")
        clips.append(clip)
    if out_path is not None:
        save_clips(out_path, clips, walker_version=walker_version)
    return clips
