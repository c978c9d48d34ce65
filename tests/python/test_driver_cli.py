"""pericrack.cli's command line: help for every subcommand and argument, --seeds as a
count or a list, results outside the checkout by default, user mistakes as messages (no
traceback). Nothing here runs LAMMPS."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from conftest import PERICRACK


def cli(*args, env=None):
    e = dict(os.environ, **(env or {}))
    return subprocess.run([*PERICRACK, *args], capture_output=True, text=True, env=e, timeout=60)


def test_every_subcommand_has_help():
    from pericrack.__main__ import STUDIES, VERBS
    top = cli("--help")
    assert top.returncode == 0
    for sub in ("run", "sweep", "report", "list", "gen-crescent", "deck", "study", "vtk", "render", "energy"):
        assert f"\n  {sub} " in top.stdout
    for sub in set(VERBS) - {"study"}:
        h = cli(sub, "--help")
        assert h.returncode == 0 and h.stdout.startswith(f"usage: python3 -m pericrack {sub} "), (sub, h.stderr)
    for s in STUDIES:
        h = cli("study", s, "--help")
        assert h.returncode == 0 and h.stdout.startswith(f"usage: python3 -m pericrack study {s} "), (s, h.stderr)
    assert cli("nosuch").returncode == 2 and "no verb 'nosuch'" in cli("nosuch").stderr
    assert cli("study", "nosuch").returncode == 2
    run = cli("run", "--help").stdout.replace("\n", " ")
    for name in ("reference", "crescent", "density_<m>_s<k>", "area_<A>_s<k>"):
        assert name in run
    sw = " ".join(cli("sweep", "--help").stdout.split())
    for name in ("reference", "densities", "areas", "crescent", "all"):
        assert f"{name}:" in sw
    assert "faster, see docs/performance.md" in run and "4x" not in run
    assert "--seeds 1 2 7" in run and "~/pericrack-results" in run


def test_options_without_help_text_none():
    """argparse shows an option without help as its name alone: none of the driver's."""
    import argparse
    from pericrack import cli as drv
    captured = []
    orig = argparse.ArgumentParser.add_argument

    def spy(self, *a, **kw):
        captured.append((a, kw.get("help")))
        return orig(self, *a, **kw)
    argparse.ArgumentParser.add_argument = spy
    try:
        with pytest.raises(SystemExit):
            drv.main(["run", "--help"])
    finally:
        argparse.ArgumentParser.add_argument = orig
    missing = [a for a, h in captured if not h and a != ("-h", "--help")]
    assert captured and not missing, missing


@pytest.mark.parametrize("seeds, want, absent", [
    (["2"], ["density_0.75_s1", "density_1.25_s2"], ["density_0.75_s3"]),
    (["1", "2", "7"], ["density_0.75_s7", "density_1.00_s2"], ["density_0.75_s3"]),
    (["3-4"], ["density_1.25_s3", "density_1.25_s4"], ["density_1.25_s1", "density_1.25_s5"]),
])
def test_seeds_count_or_list(tmp_path, seeds, want, absent):
    out = cli("list", "densities", "--results", str(tmp_path), "--seeds", *seeds)
    assert out.returncode == 0, out.stderr
    names = [l.split()[0] for l in out.stdout.splitlines()]
    assert names[0] == "reference"
    assert all(w in names for w in want) and not any(a in names for a in absent)
    assert all(l.split()[-1] == "new" for l in out.stdout.splitlines())


def test_results_outside_the_checkout_by_default(tmp_path):
    e = {k: v for k, v in os.environ.items() if k != "PERICRACK_RESULTS"}
    e["HOME"] = str(tmp_path)
    out = subprocess.run([*PERICRACK, "report", "reference", "--dx", "0.004", "--pair",
                          "peri/pmb/fast"], capture_output=True, text=True, env=e, timeout=60)
    want = tmp_path / "pericrack-results" / "kw-dx4mm-fast"
    assert out.returncode == 2 and f"no results folder {want}" in out.stderr
    root = cli("report", "reference", "--dx", "0.004", env={"PERICRACK_RESULTS": str(tmp_path / "r")})
    assert f"no results folder {tmp_path / 'r' / 'kw-dx4mm'}" in root.stderr


@pytest.mark.parametrize("args, msg", [
    (["run", "density_x_s1"], "unknown case 'density_x_s1'"),
    (["run", "area_A7_s1"], "unknown case 'area_A7_s1' (the names: reference (kw), crescent"),
    (["list", "densities", "--seeds", "0"], "seeds: a count must be at least 1"),
    (["list", "densities", "--seeds", "1", "x"], "--seeds: 'x' is not a number"),
    (["list", "densities", "--seeds", "1", "1"], "seeds: 1 given twice"),
    (["run", "reference", "--dx", "-1"], "--dx: a positive spacing"),
    (["report", "reference", "--label", "a/b"], "--label: letters, digits"),
])
def test_user_mistakes_are_messages(tmp_path, args, msg):
    out = cli(*args, "--results", str(tmp_path))
    assert out.returncode == 2 and msg in out.stderr, out.stderr
    assert "Traceback" not in out.stderr


def test_sweep_name_is_checked_with_the_choices():
    out = cli("sweep", "everything")
    assert out.returncode == 2 and "invalid choice: 'everything'" in out.stderr and "densities" in out.stderr
