"""The CMU downloader against a local HTTP server on 127.0.0.1 (nothing reaches the internet)."""

from __future__ import annotations

import argparse
import functools
import http.server
import os
import shutil
import threading
from pathlib import Path

import pytest

from baselines.mocap import cli as mocap_cli
from baselines.mocap import load_clips
from baselines.mocap.download import ATTRIBUTION, CLIP_LISTS, clip_urls, download_clips
from baselines.mocap.paths import MOCAP_ENV, require_mocap_dir

# A two-bone skeleton and a 3-frame motion in the CMU text formats (comments, CRLF).
SYNTHETIC_ASF = """# synthetic\r
:version 1.10\r
:name test\r
:units\r
  mass 1.0\r
  length 0.45\r
  angle deg\r
:root\r
  order TX TY TZ RX RY RZ\r
  axis XYZ\r
  position 0 0 0\r
  orientation 0 0 0\r
:bonedata\r
  begin\r
     id 1\r
     name lfemur\r
     direction 0 -1 0\r
     length 7.0\r
     axis 0 0 20 XYZ\r
    dof rx ry rz\r
  end\r
  begin\r
     id 2\r
     name ltibia\r
     direction 0 -1 0\r
     length 7.5\r
     axis 0 0 20 XYZ\r
    dof rx\r
  end\r
:hierarchy\r
  begin\r
    root lfemur\r
    lfemur ltibia\r
  end\r
"""
SYNTHETIC_AMC = "#!OML:ASF\n:FULLY-SPECIFIED\n:DEGREES\n" + "".join(
    f"{i}\nroot 0 17 {i} 0 0 0\nlfemur {i} 0 0\nltibia {2 * i}\n" for i in range(1, 4))


class Server:
    """Serves ``root`` on 127.0.0.1 and records the paths asked for."""

    def __init__(self, root: Path):
        self.requests: list[str] = []
        server = self

        class Handler(http.server.SimpleHTTPRequestHandler):
            def do_GET(self):
                server.requests.append(self.path)
                super().do_GET()

            def log_message(self, *args):
                pass

        self.httpd = http.server.ThreadingHTTPServer(
            ("127.0.0.1", 0), functools.partial(Handler, directory=str(root)))
        self.url = f"http://127.0.0.1:{self.httpd.server_port}/subjects"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def site(tmp_path):
    """A mirror of the CMU layout: subjects/99/99.asf, 99_01.amc, 99_02.amc (garbage)."""
    root = tmp_path / "site"
    folder = root / "subjects" / "99"
    folder.mkdir(parents=True)
    (folder / "99.asf").write_text(SYNTHETIC_ASF, newline="")
    (folder / "99_01.amc").write_text(SYNTHETIC_AMC)
    (folder / "99_02.amc").write_text("<html>Service unavailable</html>\n")
    server = Server(root)
    yield server, root
    server.close()


def test_downloads_verifies_keeps_and_credits(site, tmp_path):
    server, _ = site
    out = tmp_path / "mocap"
    paths = download_clips(["99_01"], out, base_url=server.url, timeout=10)
    assert paths == [out / "99_01.amc"]
    assert sorted(p.name for p in out.iterdir()) == ["99.asf", "99_01.amc", "ATTRIBUTION.txt"]
    assert (out / "ATTRIBUTION.txt").read_text() == ATTRIBUTION
    assert "mocap.cs.cmu.edu" in ATTRIBUTION and "NSF EIA-0196217" in ATTRIBUTION
    assert server.requests == ["/subjects/99/99.asf", "/subjects/99/99_01.amc"]
    download_clips(["99_01"], out, base_url=server.url, timeout=10)
    assert len(server.requests) == 2  # already there: not fetched again


def test_missing_and_corrupt_clips_are_refused(site, tmp_path):
    server, _ = site
    out = tmp_path / "mocap"
    with pytest.raises(FileNotFoundError, match=r"99_07.amc: HTTP 404"):
        download_clips(["99_07"], out, base_url=server.url, timeout=10)
    with pytest.raises(ValueError, match="99_02.amc is not a valid CMU AMC file"):
        download_clips(["99_02"], out, base_url=server.url, timeout=10)
    assert not (out / "99_02.amc").exists() and not (out / "99_07.amc").exists()
    assert [p.name for p in out.iterdir()] == ["99.asf"]  # no temporaries left behind
    with pytest.raises(ValueError, match="not of the CMU form"):
        download_clips(["walk"], out, base_url=server.url)


def test_cli_downloads_and_converts_dev_clip(tmp_path, capsys):
    """With the development clips: serve a real CMU clip, download and convert it (2019)."""
    source = os.environ.get(MOCAP_ENV)
    if not source or not (Path(source) / "02_01.amc").exists():
        pytest.skip(f"development CMU clips not found (set {MOCAP_ENV})")
    root = tmp_path / "site"
    (root / "subjects" / "02").mkdir(parents=True)
    for name in ("02.asf", "02_01.amc"):
        shutil.copy(Path(source) / name, root / "subjects" / "02" / name)
    server = Server(root)
    try:
        out = tmp_path / "mocap"
        assert mocap_cli.main(["download", "--clips", "02_01", "--out", str(out),
                               "--base-url", server.url]) == 0
    finally:
        server.close()
    printed = capsys.readouterr().out
    assert "converted onto the 2019 humanoid" in printed and "NSF EIA-0196217" in printed
    (clip,) = load_clips(out / "converted-2019.npz")
    assert clip.name == "02_01" and clip.num_steps == 96
    assert require_mocap_dir(out) == out


def test_urls_and_lists():
    assert clip_urls("02_01") == ("http://mocap.cs.cmu.edu/subjects/02/02.asf",
                                  "http://mocap.cs.cmu.edu/subjects/02/02_01.amc")
    assert clip_urls("140_03")[1].endswith("/subjects/140/140_03.amc")
    assert {"football", "dev"} <= set(CLIP_LISTS)
    assert {"10_01", "11_01", "140_03", "16_17", "02_03"} <= set(CLIP_LISTS["football"])


def test_football_list_names_what_the_shipped_decoder_needs():
    """``download --list football`` fetches every trial that the shipped decoder (the 11 dev
    clips) and the ``football`` preset convert."""
    from baselines.stage1.config import FOOTBALL_RECIPE_CLIPS, football

    assert football().data.clips == FOOTBALL_RECIPE_CLIPS
    assert set(FOOTBALL_RECIPE_CLIPS) <= set(CLIP_LISTS["football"])
    assert len(CLIP_LISTS["football"]) == 104 and set(CLIP_LISTS["dev"]) <= set(
        CLIP_LISTS["football"])


def test_no_clips_says_how_to_get_them(tmp_path, monkeypatch):
    """A folder the user named (here ``$HUMANOID_FOOTBALL_MOCAP``) is used as it is: without
    the clips the run stops, naming the clips it needs."""
    from baselines.stage1.cli import main

    monkeypatch.setenv(MOCAP_ENV, str(tmp_path / "empty"))
    with pytest.raises(SystemExit, match="python -m baselines.mocap download --clips 02_01 "
                                         "02_03 --out"):
        main(["convert", "--workdir", str(tmp_path / "run"), "--tiny"])
    with pytest.raises(FileNotFoundError, match="download --list football"):
        require_mocap_dir()


def test_tiny_runs_on_the_shipped_clips_without_a_mocap_folder(tmp_path, monkeypatch, capsys):
    from baselines.mocap import paths
    from baselines.stage1.cli import main

    monkeypatch.delenv(MOCAP_ENV, raising=False)
    monkeypatch.setattr(paths, "user_mocap_dir", lambda: tmp_path / "nothing downloaded")
    shipped = paths.shipped_mocap_dir()
    assert require_mocap_dir(clips=paths.SHIPPED_CLIPS) == shipped
    assert CLIP_LISTS["tiny"] == paths.SHIPPED_CLIPS
    assert "mocap.cs.cmu.edu" in (shipped / "README.md").read_text()
    with pytest.raises(FileNotFoundError, match="--clips 10_01"):  # not shipped: download it
        require_mocap_dir(clips=("10_01",))
    main(["convert", "--workdir", str(tmp_path / "run"), "--tiny"])
    out = capsys.readouterr().out
    assert "the 2 CMU clips shipped with the package" in out
    assert "2 snippets from 2 clips" in out


def test_download_offline_is_one_line(tmp_path):
    from baselines.mocap.cli import main

    with pytest.raises(SystemExit) as exit_:  # port 9 (discard): refused at once, offline
        main(["download", "--list", "tiny", "--out", str(tmp_path), "--timeout", "5",
              "--base-url", "http://127.0.0.1:9/subjects"])
    message = str(exit_.value.code)
    assert message.startswith("mocap download: could not download http://127.0.0.1:9/")
    assert "\n" not in message and "--tiny needs only 02_01 02_03" in message


@pytest.mark.parametrize("parser", ["stage1", "mocap download"])
def test_every_cli_option_has_help_with_its_default(parser):
    if parser == "stage1":
        from baselines.stage1.cli import build_parser

        built = build_parser()
    else:
        built = mocap_cli.build_parser()._subparsers._group_actions[0].choices["download"]
    assert built.prog.startswith("python -m baselines.")
    assert built.formatter_class is argparse.ArgumentDefaultsHelpFormatter
    for action in built._actions:
        if isinstance(action, argparse._HelpAction):
            continue
        assert action.help, f"{parser}: {action.dest} has no help"
    text = built.format_help()
    assert text.count("(default:") >= len(built._actions) - 3
