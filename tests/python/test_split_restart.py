"""A run split in two, with or without a restart onto another rank count, against one run.

Every style with state takes part: fix peri/precut (per-atom run damage), fix peri/impactor
(the rigid body), fix peri/timestep (`set`: the measured limit), compute crack/tip. Without bond
breaking near the split, a continued run is the uninterrupted run bit for bit; a restart is that
run up to the round-off of re-ordered atoms. With bonds breaking at the step where the run is
split, stock PERI itself makes the two differ (shown here with a stock-only deck): peri/pmb breaks
a bond after adding its force, so the last step of a run still feels bonds that the next run's
setup force evaluation no longer has. docs/restart.md explains it."""
import re

import numpy as np
import pytest

from peri_setup import block

DX = 0.002
STYLES = """
fix cut all peri/precut segment 10.5 -1 10.5 4.5 -1 6
fix imp all peri/impactor cylinder axis x center 0.0485 0.009 0.005 radius 0.004 length 0.02 &
    mass 0.05 velocity -40 0 0 contact kinematic units box
fix dtc all peri/timestep set 0.5
compute tip all crack/tip seed 4 4 2 units lattice
"""
OUT = """
compute dmg all damage/atom
variable t equal time
thermo_style custom step v_t f_imp[1] f_imp[4] f_imp[5] f_dtc[1] c_tip[4]
thermo_modify format float %.17g
dump f all custom {every} final.txt id x y z vx vy vz c_dmg f_cut[1] f_cut[2]
dump_modify f sort id format float %.17g
"""


def deck(plugin, s0, styles=STYLES, dt=""):
    s = block(20, 10, 6, DX, plugin=plugin, s0=s0) + """
neigh_modify delay 0 every 1 check yes
region left block INF 4.5 INF INF INF INF units lattice
group left region left
velocity left set -30 5 0 units box
fix 1 all nve
""" + styles + dt
    return s


def final(wd):
    text = (wd / "final.txt").read_text().split("ITEM: TIMESTEP")[-1]
    rows = np.loadtxt(text.splitlines()[9:])
    return rows[np.argsort(rows[:, 0])]


def last_row(log):
    rows = re.findall(r"^\s+(\d+)((?:\s+\S+){6})\s*$", log, re.M)
    return int(rows[-1][0]), np.array(rows[-1][1].split(), float)


def continued(run, plugin, s0, nprocs=1):
    one, wd1 = run(deck(plugin, s0) + OUT.format(every=250) + "run 250\n", nprocs=nprocs)
    two, wd2 = run(deck(plugin, s0) + OUT.format(every=250) + "run 150\nrun 100\n", nprocs=nprocs)
    return (last_row(one), final(wd1)), (last_row(two), final(wd2))


@pytest.mark.parametrize("nprocs", [1, 2])
def test_continued_run_is_the_uninterrupted_run(run, plugin, nprocs):
    (r1, f1), (r2, f2) = continued(run, plugin, s0=1.0, nprocs=nprocs)
    assert r1[0] == r2[0] == 250
    assert r1[1][2] > -40 + 1.0            # the impactor was slowed down by the contact
    np.testing.assert_array_equal(r1[1], r2[1])
    np.testing.assert_array_equal(f1, f2)
    assert f1[:, 8].max() > 0.1            # the pre-cut is in the state (damage count)


def test_host_split_differs_when_bonds_break_at_the_split(run, plugin):
    """Stock peri/pmb alone, weak bonds: the continued run leaves the uninterrupted one. Should a
    later LAMMPS make these equal, the page that explains the difference must change."""
    stock = deck(plugin, 0.002, styles="", dt="timestep 1.8938395e-07\n") + \
        "dump f all custom 250 final.txt id x y z vx vy vz\ndump_modify f sort id format float %.17g\n"
    _, wd1 = run(stock + "run 250\n")
    _, wd2 = run(stock + "run 150\nrun 100\n")
    assert np.abs(final(wd1)[:, 1:4] - final(wd2)[:, 1:4]).max() > 1e-8


def restart_pair(run, plugin, n_first, n_second, s0):
    """150 steps on n_first ranks, write_restart, 100 more on n_second ranks; against the same
    split (two run commands) in one process on n_first ranks."""
    base = deck(plugin, s0)
    coeff = re.search(r"^pair_coeff.*$", base, re.M).group(0)
    ref, wref = run(base + OUT.format(every=100) + "run 150\nrun 100\n", nprocs=n_first)
    _, wd = run(base + "run 150\nwrite_restart r.bin\n", nprocs=n_first)
    cont = (f"units si\natom_style peri\nplugin load {plugin}\nread_restart {wd / 'r.bin'}\n"
            f"lattice sc {DX}\npair_style peri/pmb\n{coeff}\nneighbor 0.0001 bin\n"
            "neigh_modify delay 0 every 1 check yes\nfix 1 all nve\n" + STYLES +
            OUT.format(every=100) + "run 100\n")
    log, wd2 = run(cont, nprocs=n_second)
    return (last_row(ref), final(wref)), (last_row(log), final(wd2)), log


@pytest.mark.parametrize("n_first,n_second", [(1, 2), (2, 1)])
def test_restart_onto_another_rank_count(run, plugin, n_first, n_second):
    (r1, f1), (r2, f2), log = restart_pair(run, plugin, n_first, n_second, s0=1.0)
    assert r1[0] == r2[0] == 250
    assert "cracks cut" not in log           # restored, not cut again
    # time, impactor position and velocity, the limit: the same up to re-ordered sums
    np.testing.assert_allclose(r2[1], r1[1], rtol=1e-9, atol=0)
    np.testing.assert_allclose(f2[:, 1:4], f1[:, 1:4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(f2[:, 4:7], f1[:, 4:7], rtol=0, atol=1e-6)
    np.testing.assert_allclose(f2[:, 7:], f1[:, 7:], rtol=0, atol=1e-12)


@pytest.mark.parametrize("n_first,n_second", [(1, 2), (2, 1)])
def test_restart_with_breaking_keeps_the_run_damage(run, plugin, n_first, n_second):
    """Weak bonds breaking through the whole run: the restarted run breaks the same bonds as the
    same split without a restart (the run damage of the precut fix, total damage/atom)."""
    (r1, f1), (r2, f2), _ = restart_pair(run, plugin, n_first, n_second, s0=0.003)
    assert f1[:, 9].max() > 0.2              # bonds broke during the run
    np.testing.assert_allclose(f2[:, 7:], f1[:, 7:], rtol=0, atol=1e-9)
    np.testing.assert_allclose(f2[:, 1:4], f1[:, 1:4], rtol=0, atol=1e-9)
