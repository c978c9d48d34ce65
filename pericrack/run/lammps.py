"""The one way this package starts LAMMPS, finds the plugin and asks the host's version.

  PLUGIN                  the plugin file: $PERICRACK_PLUGIN, else build/pericrackplugin.so of the checkout
  mpi_prefix(np_)         the launcher words for np_ MPI ranks ([] for one)
  lmp_command(args, np_)  the command line of the lmp executable ($LMP, else lmp on PATH) on np_ ranks
  python_command(args, np_)  the same for this Python interpreter (a worker using LAMMPS' Python module)
  run_lmp(args, cwd, ...) run lmp there; returns the CompletedProcess (text output)
  lammps_version()        the version number of the host's LAMMPS Python module (e.g. 20260704)
  lammps_version_line(lmp)  the version line of `lmp -h`"""
import functools
import os
import pathlib
import shutil
import subprocess
import sys

from .. import ROOT

PLUGIN = pathlib.Path(os.environ.get("PERICRACK_PLUGIN", ROOT / "build" / "pericrackplugin.so"))
PACKAGE_PARENT = pathlib.Path(__file__).resolve().parents[2]   # the folder holding pericrack/


def child_env(**extra):
    """The environment of a LAMMPS child: one OpenMP thread, and this package importable (a
    checkout that is not installed: its folder goes first on the child's PYTHONPATH)."""
    path = os.environ.get("PYTHONPATH")
    env = dict(os.environ, OMP_NUM_THREADS="1",
               PYTHONPATH=str(PACKAGE_PARENT) + (os.pathsep + path if path else ""))
    env.update({k: str(v) for k, v in extra.items()})
    return env


def mpi_prefix(np_):
    """The launcher words for np_ ranks ([] for one): Open MPI's mpirun, allowed as root and
    past the core count."""
    if np_ <= 1:
        return []
    return [shutil.which("mpirun") or "mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(np_)]


def lmp_executable(lmp=None):
    return lmp or os.environ.get("LMP") or "lmp"


def lmp_command(args, np_=1, lmp=None):
    """mpirun (np_ > 1) + the lmp executable + args."""
    return mpi_prefix(np_) + [lmp_executable(lmp), *map(str, args)]


def python_command(args, np_=1):
    """mpirun (np_ > 1) + this interpreter + args (e.g. ['-m', 'pericrack.run.worker', ...])."""
    return mpi_prefix(np_) + [sys.executable, *map(str, args)]


def run_lmp(args, cwd, np_=1, timeout=600, lmp=None, **env):
    """Run lmp with args in folder cwd on np_ ranks; the CompletedProcess with its text output."""
    return subprocess.run(lmp_command(args, np_, lmp), cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=child_env(**env))


@functools.lru_cache(maxsize=None)
def lammps_version():
    """The host LAMMPS' version number (e.g. 20210929), asked in a child process: LAMMPS would
    initialise MPI in the caller itself (whose children then inherit that) and, on newer hosts,
    keep plugins loaded."""
    code = ("from lammps import lammps\nl = lammps(cmdargs=['-log', 'none', '-screen', 'none', '-nocite'])\n"
            "print(l.version())\nl.close()\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=child_env())
    if out.returncode != 0:
        raise RuntimeError(f"cannot ask the host LAMMPS its version: {out.stderr.strip()[-500:]}")
    return int(out.stdout.split()[-1])


def lammps_version_line(lmp=None):
    """The version line of `lmp -h` ('Large-scale Atomic/Molecular Massively Parallel Simulator -
    29 Sep 2021'), what a reused result of a deck sweep must have been made with."""
    lmp = lmp_executable(lmp)
    out = subprocess.run([lmp, "-h"], capture_output=True, text=True, timeout=60, env=child_env())
    for line in out.stdout.splitlines():
        if "Parallel Simulator" in line:
            return line.strip()
    raise RuntimeError(f"{lmp} -h printed no LAMMPS version line (exit {out.returncode}): {out.stderr.strip()[-300:]}")
