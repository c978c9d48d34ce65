"""tools/bootstrap-lammps.sh takes the Debian archive of the deb-src entry it adds from the
machine's own apt sources (deb822 or one-line), never from an address written in the repository."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BOOTSTRAP = ROOT / "tools" / "bootstrap-lammps.sh"


def mirror(apt):
    # without tools/sanitize.sh's LD_PRELOAD: bash and awk are not under test
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    return subprocess.run(["bash", str(BOOTSTRAP), "--print-mirror", str(apt)], capture_output=True, text=True,
                          timeout=30, env=env)


def apt_dir(tmp_path, sources=None, lists=None, one_line=None):
    d = tmp_path / "apt"
    (d / "sources.list.d").mkdir(parents=True)
    for name, text in (sources or {}).items():
        (d / "sources.list.d" / name).write_text(text)
    for name, text in (lists or {}).items():
        (d / "sources.list.d" / name).write_text(text)
    if one_line is not None:
        (d / "sources.list").write_text(one_line)
    return d


DEB822 = """Types: deb
# a snapshot would go here
URIs: http://security.example.invalid/debian-security
Suites: bookworm-security
Components: main

Types: deb-src
URIs: http://src.example.invalid/debian
Suites: sid
Components: main

Types: deb
URIs: http://off.example.invalid/debian
Suites: bookworm
Components: main
Enabled: no

Types: deb
URIs: http://mirror.example.invalid/debian/ http://second.example.invalid/debian
Suites: bookworm bookworm-updates
Components: main contrib
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
"""


def test_deb822_sources(tmp_path):
    # the security, deb-src-only and disabled stanzas are passed over; the first URI, no trailing /
    r = mirror(apt_dir(tmp_path, sources={"debian.sources": DEB822, "other.sources.disabled": "Types: deb\nURIs: "
                                          "http://never.example.invalid/x\nSuites: bookworm\n"}))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "http://mirror.example.invalid/debian"


def test_one_line_sources(tmp_path):
    text = ("# deb http://commented.example.invalid/debian bookworm main\n"
            "deb-src http://src.example.invalid/debian bookworm main\n"
            "deb http://security.example.invalid/debian-security bookworm-security main\n"
            "deb [arch=amd64 signed-by=/usr/share/keyrings/k.gpg] http://proxy.example.invalid:3142/debian bookworm main\n")
    r = mirror(apt_dir(tmp_path, one_line=text))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "http://proxy.example.invalid:3142/debian"
    # a .list file in sources.list.d counts as well
    r = mirror(apt_dir(tmp_path / "b", lists={"m.list": "deb http://list.example.invalid/debian/ trixie main\n"}))
    assert r.stdout.strip() == "http://list.example.invalid/debian"


def test_deb822_before_one_line_and_no_archive_is_an_error(tmp_path):
    both = apt_dir(tmp_path, sources={"debian.sources": DEB822},
                   one_line="deb http://one-line.example.invalid/debian bookworm main\n")
    assert mirror(both).stdout.strip() == "http://mirror.example.invalid/debian"
    r = mirror(apt_dir(tmp_path / "none", one_line="deb-src http://src.example.invalid/debian sid main\n"))
    assert r.returncode != 0 and "no Debian archive in the apt sources" in r.stderr


def test_no_archive_address_in_the_repository():
    # an address of the archive written anywhere tracked (the bootstrap used to hard-code it)
    addr = "deb." + "debian.org"
    env = {k: v for k, v in os.environ.items() if k != "LD_PRELOAD"}
    r = subprocess.run(["git", "-C", str(ROOT), "grep", "-n", "-i", addr], capture_output=True, text=True, env=env)
    if r.returncode == 128:
        pytest.skip("not a git checkout")
    assert r.returncode == 1 and r.stdout == "", r.stdout
