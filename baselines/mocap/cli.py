"""Command line of the mocap tools: ``python -m baselines.mocap {download,lists}``.

``download`` fetches CMU ASF/AMC clips from the database's site into a folder (the user data
folder by default, see ``baselines.mocap.paths``), verifies them by parsing and converts them
onto the CMU humanoid (``converted-<walker_version>.npz``). Stage 1 then reads the folder:
``python -m baselines.stage1 convert --mocap DIR`` (or ``$HUMANOID_FOOTBALL_MOCAP``).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from baselines.mocap.download import (
    ATTRIBUTION,
    CLIP_LISTS,
    CMU_BASE_URL,
    FOOTBALL_CLIPS,
    convert_clips,
    download_clips,
)
from baselines.mocap.paths import MOCAP_ENV, SHIPPED_CLIPS, default_mocap_dir


def _download(args: argparse.Namespace) -> None:
    clips = list(args.clips or []) + [c for name in args.list or [] for c in CLIP_LISTS[name]]
    if not clips:
        raise SystemExit("name clips with --clips 02_01 10_01 ... or --list "
                         + " / ".join(CLIP_LISTS))
    out = args.out or default_mocap_dir()
    try:
        paths = download_clips(clips, out, base_url=args.base_url, timeout=args.timeout)
    except (ConnectionError, FileNotFoundError, ValueError) as error:  # offline, bad name
        shipped = " ".join(SHIPPED_CLIPS)
        raise SystemExit(f"mocap download: {error} (--tiny needs only {shipped}, which the "
                         "package ships: no download needed)") from None
    print(f"{len(paths)} clips verified in {out}")
    if args.convert:
        target = Path(out) / f"converted-{args.walker_version}.npz"
        converted = convert_clips(paths, args.walker_version, out_path=target)
        seconds = sum(c.duration for c in converted)
        print(f"converted onto the {args.walker_version} humanoid: {seconds:.1f} s -> {target}")
    print(ATTRIBUTION, end="")


def _lists(args: argparse.Namespace) -> None:
    for name, clips in CLIP_LISTS.items():
        print(f"{name}: {' '.join(clips)}")
    print("\nfootball clips (CMU index descriptions):")
    for clip, what in FOOTBALL_CLIPS.items():
        print(f"  {clip:7s} {what}")


def build_parser() -> argparse.ArgumentParser:
    formatter = argparse.ArgumentDefaultsHelpFormatter
    parser = argparse.ArgumentParser(prog="python -m baselines.mocap", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("download", help="fetch, verify and convert CMU ASF/AMC clips",
                       formatter_class=formatter, prog="python -m baselines.mocap download")
    p.add_argument("--clips", nargs="+", metavar="SS_NN", help="CMU trials, e.g. 02_01 10_01")
    p.add_argument("--list", nargs="+", choices=sorted(CLIP_LISTS),
                   help="named clip lists (see `python -m baselines.mocap lists`)")
    p.add_argument("--out", type=Path, default=None,
                   help=f"folder for the ASF/AMC files (None: ${MOCAP_ENV}, else "
                        f"{default_mocap_dir()})")
    p.add_argument("--base-url", default=CMU_BASE_URL,
                   help="where subjects/SS/SS_NN.amc are served (a mirror, or a test server)")
    p.add_argument("--timeout", type=float, default=60.0, help="seconds per HTTP request")
    p.add_argument("--walker-version", choices=("2019", "2020"), default="2019",
                   help="humanoid the clips are converted onto (2019: the paper's body)")
    p.add_argument("--no-convert", dest="convert", action="store_false",
                   help="only download and verify (parse) the files (converting: %(default)s)")
    p.set_defaults(fn=_download)
    p = sub.add_parser("lists", help="print the named clip lists",
                       formatter_class=formatter, prog="python -m baselines.mocap lists")
    p.set_defaults(fn=_lists)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.fn(args)
    return 0
