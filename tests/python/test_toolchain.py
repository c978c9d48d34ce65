"""The toolchain itself: the plugin loads into the host, reloads as documented, runs under MPI."""
import re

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
