"""Where the CMU ASF/AMC clips live: ``$HUMANOID_FOOTBALL_MOCAP`` or the user's data folder.

No default points outside the user's own folders. The default is
``platformdirs.user_data_dir("humanoid-football")/mocap/cmu`` when platformdirs is
installed, else ``~/.cache/humanoid-football/mocap/cmu``; ``python -m baselines.mocap
download`` fills it.
"""

from __future__ import annotations

import os
from pathlib import Path

#: Environment variable naming the folder of CMU ASF/AMC files.
MOCAP_ENV = "HUMANOID_FOOTBALL_MOCAP"


def user_mocap_dir() -> Path:
    """The default download folder of CMU clips in the user's data directory."""
    try:
        import platformdirs
    except ModuleNotFoundError:
        return Path.home() / ".cache" / "humanoid-football" / "mocap" / "cmu"
    return Path(platformdirs.user_data_dir("humanoid-football")) / "mocap" / "cmu"


def default_mocap_dir() -> Path:
    """``$HUMANOID_FOOTBALL_MOCAP`` if set, else :func:`user_mocap_dir`."""
    env = os.environ.get(MOCAP_ENV)
    return Path(env) if env else user_mocap_dir()


def how_to_get_clips(folder: Path) -> str:
    """The instruction printed when ``folder`` holds no clips."""
    return (f"no CMU mocap clips (*.amc with their SS.asf) in {folder}; download them with\n"
            f"  python -m baselines.mocap download --list football --out {folder}\n"
            f"or point {MOCAP_ENV} (or --mocap) at a folder of ASF/AMC files, or use "
            "--hdf5 with dm_control's cmu_2020 file")


def require_mocap_dir(folder: str | os.PathLike[str] | None = None) -> Path:
    """``folder`` (default :func:`default_mocap_dir`) if it holds AMC clips, else a clear error."""
    path = Path(folder) if folder is not None else default_mocap_dir()
    if not path.is_dir() or not any(path.glob("*.amc")):
        raise FileNotFoundError(how_to_get_clips(path))
    return path
