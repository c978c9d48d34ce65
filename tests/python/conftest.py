"""Shared fixtures of the LAMMPS-level tests: the plugin, a LAMMPS instance, MPI runs."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

from pericrack.run.lammps import PLUGIN, child_env, lammps_version, lmp_command

ROOT = pathlib.Path(__file__).resolve().parents[2]
# the package's command line; the checkout goes on the children's PYTHONPATH (child_env), so a
# test's child finds the package from any working directory
PERICRACK = [sys.executable, "-m", "pericrack"]
os.environ.update(PYTHONPATH=child_env()["PYTHONPATH"])


# What the supported hosts do where they differ (read in each host's source, checked by the tests
# that name them): the host of a run is the LAMMPS of the Python module (tools/run-tests.sh).
HOSTS = {
    20210929: dict(name="29Sep2021", plugins_survive_clear=False, plugin_path_autoload=False,
                   breaks_on_first_step=False, atom_variable_takes_global_fix=True, cuts_short_lists=True,
                   smin_rule=False),
    20250204: dict(name="4Feb2025", plugins_survive_clear=False, plugin_path_autoload=True,
                   breaks_on_first_step=False, atom_variable_takes_global_fix=False, cuts_short_lists=False,
                   smin_rule=False),
    20260704: dict(name="4Jul2026", plugins_survive_clear=True, plugin_path_autoload=True,
                   breaks_on_first_step=True, atom_variable_takes_global_fix=False, cuts_short_lists=True,
                   smin_rule=True),
}


def host_date():
    """The host LAMMPS' version number (e.g. 20210929): the package's probe."""
    return lammps_version()


def host():
    """The facts of HOSTS for this run's host; fails for a host the tests do not know."""
    d = host_date()
    assert d in HOSTS, f"host LAMMPS {d} is none of the supported {sorted(HOSTS)}"
    return HOSTS[d]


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
    proc = subprocess.run(lmp_command(["-in", "in.lmp", "-log", "log.lammps", "-nocite", *extra], nprocs),
                          cwd=workdir, capture_output=True, text=True, timeout=timeout, env=child_env())
    log = (workdir / "log.lammps").read_text() if (workdir / "log.lammps").exists() else ""
    if proc.returncode != 0:
        raise AssertionError(f"lmp failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-2000:]}")
    return log


def lammps_error(script, workdir, nprocs=1):
    """Run a script that must fail; return the ERROR line LAMMPS printed."""
    workdir = pathlib.Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.lmp").write_text(script)
    proc = subprocess.run(lmp_command(["-in", "in.lmp", "-log", "none", "-nocite"], nprocs), cwd=workdir,
                          capture_output=True, text=True, timeout=120, env=child_env())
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
