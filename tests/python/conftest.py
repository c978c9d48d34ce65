"""Shared fixtures of the LAMMPS-level tests: the plugin, a LAMMPS instance, MPI runs."""
import os
import pathlib
import re
import shutil
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PLUGIN = pathlib.Path(os.environ.get("PERICRACK_PLUGIN", ROOT / "build" / "pericrackplugin.so"))


def pytest_configure(config):
    if not PLUGIN.exists():
        raise pytest.UsageError(f"{PLUGIN} not built: run tools/build.sh (or tools/run-tests.sh)")


@pytest.fixture
def plugin():
    return str(PLUGIN)


@pytest.fixture
def lmp(tmp_path):
    """A serial LAMMPS instance (its own working directory), closed after the test."""
    import lammps
    cwd = os.getcwd()
    os.chdir(tmp_path)
    inst = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    yield inst
    inst.close()
    os.chdir(cwd)


def run_lmp(script, workdir, nprocs=1, timeout=600, extra=()):
    """Run the lmp binary on an input script text with nprocs MPI ranks; return the log text.

    Raises AssertionError with the log tail when LAMMPS fails."""
    workdir = pathlib.Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.lmp").write_text(script)
    cmd = ["lmp", "-in", "in.lmp", "-log", "log.lammps", "-nocite", *extra]
    if nprocs > 1:
        cmd = [shutil.which("mpirun") or "mpirun", "--allow-run-as-root", "--oversubscribe",
               "-np", str(nprocs), *cmd]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout, env=env)
    log = (workdir / "log.lammps").read_text() if (workdir / "log.lammps").exists() else ""
    if proc.returncode != 0:
        raise AssertionError(f"lmp failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-2000:]}")
    return log


def lammps_error(script, workdir, nprocs=1):
    """Run a script that must fail; return the ERROR line LAMMPS printed."""
    workdir = pathlib.Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.lmp").write_text(script)
    cmd = ["lmp", "-in", "in.lmp", "-log", "none", "-nocite"]
    if nprocs > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs), *cmd]
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, OMP_NUM_THREADS="1"))
    out = proc.stdout + proc.stderr
    m = re.search(r"ERROR.*", out)
    assert proc.returncode != 0 and m, f"expected a LAMMPS error, got rc={proc.returncode}:\n{out[-2000:]}"
    assert "Segmentation" not in out and "signal" not in out.lower(), out[-2000:]
    # under tools/sanitize.sh: a sanitizer finding is no expected failure
    assert "runtime error:" not in out and "Sanitizer" not in out, out[-2000:]
    return m.group(0)


def warnings_of(log):
    return re.findall(r"WARNING.*", log)


@pytest.fixture
def run(tmp_path):
    counter = {"n": 0}

    def _run(script, nprocs=1, **kw):
        counter["n"] += 1
        return run_lmp(script, tmp_path / f"run{counter['n']}", nprocs=nprocs, **kw), tmp_path / f"run{counter['n']}"
    return _run


@pytest.fixture
def fails(tmp_path):
    counter = {"n": 0}

    def _fails(script, nprocs=1):
        counter["n"] += 1
        return lammps_error(script, tmp_path / f"err{counter['n']}", nprocs=nprocs)
    return _fails
