"""Where the CMU ASF/AMC clips live: ``$HUMANOID_FOOTBALL_MOCAP`` or the user's data folder.

No default points outside the user's own folders. The default is
``platformdirs.user_data_dir("humanoid-football")/mocap/cmu`` when platformdirs is
installed, else ``~/.cache/humanoid-football/mocap/cmu``; ``python -m baselines.mocap
download`` fills it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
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


#: The CMU clips the package ships (``--tiny``'s two clips; ``data/cmu/README.md`` says
#: where they come from and how to acknowledge the database).
SHIPPED_CLIPS = ("02_01", "02_03")


def shipped_mocap_dir() -> Path:
    """The package's folder of ``SHIPPED_CLIPS`` (and their skeleton ``02.asf``)."""
    return Path(__file__).parent / "data" / "cmu"


def how_to_get_clips(folder: Path, clips: Sequence[str] = ()) -> str:
    """The instruction printed when ``folder`` lacks the clips (``clips``; empty: any)."""
    which = f"--clips {' '.join(clips)}" if clips else "--list football"
    return (f"no CMU mocap clips ({', '.join(clips) or '*.amc'} with their SS.asf) in {folder}; "
            f"download them with `python -m baselines.mocap download {which} --out {folder}`, "
            f"or point {MOCAP_ENV} (or --mocap) at a folder of ASF/AMC files, or use "
            "--hdf5 with dm_control's cmu_2020 file")


def _holds(path: Path, clips: Sequence[str]) -> bool:
    if not path.is_dir():
        return False
    if clips:
        return all((path / f"{clip}.amc").exists() for clip in clips)
    return any(path.glob("*.amc"))


def require_mocap_dir(folder: str | os.PathLike[str] | None = None,
                      clips: Sequence[str] = ()) -> Path:
    """The folder of ``clips`` (empty: of any AMC clips), else a clear error: ``folder`` if
    given, else :func:`default_mocap_dir`; when that is the user's (unset ``MOCAP_ENV``) and
    lacks them, the package's own folder if it ships every one (``SHIPPED_CLIPS``)."""
    path = Path(folder) if folder is not None else default_mocap_dir()
    if _holds(path, clips):
        return path
    if folder is None and MOCAP_ENV not in os.environ and clips and \
            set(clips) <= set(SHIPPED_CLIPS):
        return shipped_mocap_dir()
    raise FileNotFoundError(how_to_get_clips(path, clips))
