"""The toolchain itself: the plugin loads into the host, reloads as documented, runs under MPI."""
import os
import pathlib
import re
import subprocess

import lammps
import pytest

from peri_setup import block

STYLES = [("fix", "peri/precut"), ("fix", "peri/impactor"), ("compute", "crack/tip")]


def fresh():
    return lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])


def test_host_has_the_packages_pericrack_needs():
    lmp = fresh()
    for pkg in ("PERI", "PLUGIN", "OPENMP", "PYTHON"):
        assert pkg in lmp.installed_packages, pkg
    assert lmp.has_exceptions
    assert lmp.has_style("pair", "peri/pmb") and lmp.has_style("pair", "peri/pmb/omp")
    assert lmp.version() == 20210929
    lmp.close()


def test_plugin_registers_every_style(plugin):
    lmp = fresh()
    assert not any(lmp.has_style(c, n) for c, n in STYLES)
    lmp.command(f"plugin load {plugin}")
    for c, n in STYLES:
        assert lmp.has_style(c, n), f"{c} {n} missing after plugin load"
    lmp.close()


def test_failed_load_is_silent_so_check_styles():
    """A missing file is only a log line in this LAMMPS version: no exception, no style."""
    lmp = fresh()
    lmp.command("plugin load /nonexistent/pericrackplugin.so")
    assert not lmp.has_style("fix", "peri/precut")
    lmp.close()


def test_load_twice_and_after_clear(plugin):
    lmp = fresh()
    lmp.command(f"plugin load {plugin}")
    lmp.command(f"plugin load {plugin}")           # second load is ignored, styles stay usable
    assert all(lmp.has_style(c, n) for c, n in STYLES)
    lmp.command("clear")                            # clear unloads every plugin in this version
    assert not any(lmp.has_style(c, n) for c, n in STYLES)
    lmp.command(f"plugin load {plugin}")
    assert all(lmp.has_style(c, n) for c, n in STYLES)
    lmp.commands_string(block(6, 4, 3) + "fix cut all peri/precut segment 2.5 -1 2.5 4 -1 3\nrun 0")
    assert lmp.numpy.extract_fix("cut", 0, 1, nrow=0) > 0
    lmp.close()


def test_mpi_two_ranks_run(run, plugin):
    log, _ = run(block(16, 8, 3, plugin=plugin) + """
fix cut all peri/precut segment 8.5 -1 8.5 4 -1 3
fix 1 all nve
timestep 1e-7
run 5
""", nprocs=2)
    assert re.search(r"Loop time of .* on 2 procs for 5 steps", log)
    assert "cracks cut" in log


BOOTSTRAP = pathlib.Path(__file__).resolve().parents[2] / "tools" / "bootstrap-lammps.sh"


def host(name):
    """PERICRACK_HOST_SRC / _PREFIX, exported by the env.sh that tools/run-tests.sh sources."""
    value = os.environ.get(f"PERICRACK_HOST_{name}")
    if not value:
        pytest.fail(f"PERICRACK_HOST_{name} not set: source the env.sh printed by tools/build.sh")
    return value


def bootstrap(tmp_path, **env):
    clean = {k: v for k, v in os.environ.items() if not k.startswith("PERICRACK_")}
    clean.update(PERICRACK_CACHE=str(tmp_path / "cache"), PERICRACK_NO_APT="1", **env)
    return subprocess.run(["bash", str(BOOTSTRAP)], capture_output=True, text=True, env=clean, timeout=120)


def test_bootstrap_names_what_is_missing(tmp_path):
    (tmp_path / "empty").mkdir()
    p = bootstrap(tmp_path, PERICRACK_LAMMPS_SRC=str(tmp_path / "empty"))
    assert p.returncode != 0 and "has no cmake/ folder" in p.stderr
    p = bootstrap(tmp_path, PERICRACK_LAMMPS_BUILD=str(tmp_path / "empty"))
    assert p.returncode != 0 and "needs PERICRACK_LAMMPS_SRC" in p.stderr
    src = host("SRC")
    p = bootstrap(tmp_path, PERICRACK_LAMMPS_BUILD=str(tmp_path / "empty"), PERICRACK_LAMMPS_SRC=src)
    assert p.returncode != 0 and "no liblammps.so" in p.stderr


def test_bootstrap_uses_a_users_build_as_is(tmp_path):
    """A user's build folder (here: a folder with the cached host's library and binary) is used
    without building anything; its env.sh gives a working lmp that loads the plugin."""
    prefix = pathlib.Path(host("PREFIX"))
    user = tmp_path / "mybuild"
    user.mkdir()
    for f in ("lib/liblammps.so", "lib/liblammps.so.0", "bin/lmp"):
        (user / pathlib.Path(f).name).symlink_to(prefix / f)
    p = bootstrap(tmp_path, PERICRACK_LAMMPS_BUILD=str(user), PERICRACK_LAMMPS_SRC=host("SRC"))
    assert p.returncode == 0, p.stderr
    env_sh = p.stdout.strip().splitlines()[-1]
    assert not (tmp_path / "cache" / "source").exists()          # nothing fetched or built
    from conftest import PLUGIN
    out = subprocess.run(["bash", "-c", f". {env_sh}; command -v lmp; echo 'plugin load {PLUGIN}' | "
                          "lmp -nocite -log none"], capture_output=True, text=True, timeout=60)
    assert str(user) in out.stdout and "Loading plugin: pre-cut cracks" in out.stdout
