"""fix peri/precut at the LAMMPS level: exact cut sets, load transfer, MPI, restart, errors."""
import re
import time

import numpy as np
import pytest
from lammps import LMP_STYLE_ATOM, LMP_STYLE_GLOBAL, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR

from peri_setup import block, HORIZON_RATIO

DX = 0.002


def per_atom(lmp, fix_id):
    ids = lmp.numpy.extract_atom("id").copy()
    arr = lmp.numpy.extract_fix(fix_id, LMP_STYLE_ATOM, LMP_TYPE_ARRAY).copy()
    order = np.argsort(ids)
    return ids[order], arr[order]


def brute_force_damage(x0, cracks, cutoff):
    """Reference: all pairs within the horizon, cut when the two ends lie on different sides
    (n.(x-c) >= 0 counts as +) and the crossing point is inside the closed rectangle."""
    n_atoms = len(x0)
    d = x0[None, :, :] - x0[:, None, :]
    r2 = np.einsum("ijk,ijk->ij", d, d)
    bonded = (r2 <= cutoff ** 2) & ~np.eye(n_atoms, dtype=bool)
    cut = np.zeros_like(bonded)
    for c, n, u, v, hu, hv, zrange in cracks:
        s = (x0 - c) @ n                          # signed distance of every point
        pos = s >= 0
        differ = pos[:, None] != pos[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = s[:, None] / (s[:, None] - s[None, :])
        hit = x0[:, None, :] + t[:, :, None] * d - c
        inside = np.abs(hit @ u) <= hu
        if zrange:    # segment: the extrusion is tested on z itself
            z = x0[:, None, 2] + t * d[:, :, 2]
            inside &= (z >= zrange[0]) & (z <= zrange[1])
        else:
            inside &= np.abs(hit @ v) <= hv
        cut |= differ & inside
    cut &= bonded
    return (cut.sum(1) / bonded.sum(1)), cut.sum() // 2


def rect(cx, cy, cz, nx, ny, nz, ux, uy, uz, lu, lv, zrange=None):
    c, n, u = np.array([cx, cy, cz]), np.array([nx, ny, nz], float), np.array([ux, uy, uz], float)
    n /= np.linalg.norm(n)
    u -= (u @ n) * n
    u /= np.linalg.norm(u)
    return c, n, u, np.cross(n, u), lu / 2, lv / 2, zrange


def test_cut_set_matches_brute_force(lmp, plugin):
    rng = np.random.default_rng(12)
    planes, refs = [], []
    size = np.array([12, 9, 5]) * DX
    for _ in range(6):                                   # random tilted planes
        c = rng.uniform(0, 1, 3) * size
        n = rng.normal(size=3)
        u = np.cross(n, rng.normal(size=3))
        lu, lv = rng.uniform(2, 8, 2) * DX
        planes.append("plane " + " ".join(f"{v:.17g}" for v in (*c, *n, *u, lu, lv)))
        refs.append(rect(*c, *n, *u, lu, lv))
    for _ in range(4):                                   # random through-thickness segments
        x1, y1, x2, y2 = rng.uniform(0, 1, 4) * np.array([size[0], size[1], size[0], size[1]])
        planes.append(f"segment {x1:.17g} {y1:.17g} {x2:.17g} {y2:.17g} {-DX:.17g} {size[2]:.17g}")
        L = np.hypot(x2 - x1, y2 - y1)
        ux, uy = (x2 - x1) / L, (y2 - y1) / L
        refs.append(rect((x1 + x2) / 2, (y1 + y2) / 2, (size[2] - DX) / 2, -uy, ux, 0, ux, uy, 0, L,
                         size[2] + DX, zrange=(-DX, size[2])))
    # a crack through a lattice plane: exercises the side convention (points exactly on it)
    planes.append(f"plane {6 * DX:.17g} {4 * DX:.17g} {2 * DX:.17g} 1 0 0 0 1 0 {6 * DX:.17g} {3 * DX:.17g}")
    refs.append(rect(6 * DX, 4 * DX, 2 * DX, 1, 0, 0, 0, 1, 0, 6 * DX, 3 * DX))

    lmp.commands_string(block(13, 10, 6, DX, plugin=plugin))
    lmp.commands_string(f"fix cut all peri/precut units box {' '.join(planes)}\nrun 0")
    ids, dmg = per_atom(lmp, "cut")
    x0 = lmp.numpy.extract_atom("x0")[np.argsort(lmp.numpy.extract_atom("id"))].copy()
    ref, nbonds = brute_force_damage(x0, refs, HORIZON_RATIO * DX)
    assert nbonds > 200
    np.testing.assert_allclose(dmg[:, 0], ref, rtol=0, atol=1e-12)
    assert lmp.numpy.extract_fix("cut", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, nrow=0) == nbonds
    assert np.all(dmg[:, 1] == 0.0)                     # nothing broke during the run


BAR = 40, 6, 6    # a bar along x, 2 mm spacing


def pull_script(plugin, notch, steps=150):
    """Left end pulled at -5 m/s: returns momentum of the right part (x > 30 lattice units)."""
    nx, ny, nz = BAR
    return block(nx, ny, nz, DX, plugin=plugin, s0=1.0) + f"""
{notch}
region left block INF 2.5 INF INF INF INF units lattice
region right block 30.5 INF INF INF INF INF units lattice
group left region left
group right region right
group free subtract all left
velocity left set -5 0 0 units box
fix pull left setforce 0 0 0
fix 1 all nve
compute pv right property/atom vx vfrac
variable p atom c_pv[1]*c_pv[2]*8000
compute pr right reduce sum v_p
timestep 1e-7
thermo_style custom step c_pr
thermo_modify format float %.10g
run {steps}
"""


def last_thermo(log, col=1):
    rows = re.findall(r"^\s+(\d+)\s+(\S+)", log, re.M)
    return float(rows[-1][col])


def test_full_notch_by_cutting_or_deleting_stops_load_transfer(run, plugin):
    intact = last_thermo(run(pull_script(plugin, ""))[0])
    cut = last_thermo(run(pull_script(plugin, "fix cut all peri/precut plane 20.5 2.5 2.5 1 0 0 0 1 0 10 10"))[0])
    deleted = last_thermo(run(pull_script(plugin, "region gap block 19.5 24 INF INF INF INF units lattice\n"
                                                  "delete_atoms region gap"))[0])
    assert intact < -1e-9                 # the pulse reached the right part in the intact bar
    assert cut == 0.0 and deleted == 0.0  # nothing crosses either notch


def bar_points():
    nx, ny, nz = BAR
    return np.array([(i, j, k) for i in range(nx) for j in range(ny) for k in range(nz)], float) * DX


def test_partial_notch_cuts_exactly_the_crossing_bonds_and_the_ligament_carries_load(run, plugin):
    """A notch through the lower half of the bar's height: the bonds it cuts are exactly those
    crossing its rectangle, counted by brute force over the lattice pairs; the bonds crossing its
    plane above it (the ligament) stay and carry load, less than the intact bar, as a deleted slot
    of the same depth does."""
    steps = 200
    notch = "fix cut all peri/precut plane 20.5 1 2.5 1 0 0 0 1 0 3 10"   # y <= 2.5 of 0..5
    intact = last_thermo(run(pull_script(plugin, "", steps))[0])
    log, _ = run(pull_script(plugin, notch, steps))
    cut = last_thermo(log)
    deleted = last_thermo(run(pull_script(plugin, "region gap block 19.5 24 INF 2.5 INF INF units lattice\n"
                                                  "delete_atoms region gap", steps))[0])
    x0 = bar_points()
    cutoff = HORIZON_RATIO * DX
    _, expected = brute_force_damage(x0, [rect(20.5 * DX, 1 * DX, 2.5 * DX, 1, 0, 0, 0, 1, 0, 3 * DX, 10 * DX)], cutoff)
    _, crossing = brute_force_damage(x0, [rect(20.5 * DX, 2.5 * DX, 2.5 * DX, 1, 0, 0, 0, 1, 0, 1, 1)], cutoff)
    assert 0 < expected < crossing                   # a notch with a ligament, not a full cut
    assert int(re.search(r"cut (\d+) bonds", log).group(1)) == expected
    assert intact < cut < 0 and intact < deleted < 0


def mpi_script(plugin):
    return block(24, 14, 4, DX, plugin=plugin) + """
region pop block 2 22 2 12 INF INF units lattice
region hole sphere 12 7 1.5 2.5 units lattice
fix cut all peri/precut segment 0 7.2 8.3 7.2 -1 4 &
    random count 25 region pop length 2 4 angle 0 180 z -1 4 seed 4242 spacing 0.5 exclude hole &
    write cracks.txt
compute dmg all damage/atom
dump d all custom 1 dump.txt x y z f_cut[1] c_dmg
dump_modify d sort id format float %.15g
run 0
"""


def test_same_cuts_on_1_2_4_ranks(run):
    from conftest import PLUGIN
    outs = []
    for n in (1, 2, 4):
        log, wd = run(mpi_script(PLUGIN), nprocs=n)
        dump = np.loadtxt(wd / "dump.txt", skiprows=9)
        # atom IDs of create_atoms depend on the decomposition: match atoms by position
        dump = dump[np.lexsort(np.round(dump[:, 2::-1].T / DX).astype(int))]
        outs.append(((wd / "cracks.txt").read_text(), dump, re.search(r"cut (\d+) bonds", log).group(1)))
    assert outs[0][2] != "0"
    for other in outs[1:]:
        assert other[0] == outs[0][0] and other[2] == outs[0][2]     # same cracks, same bond count
        np.testing.assert_array_equal(other[1][:, :3], outs[0][1][:, :3])
        # damage is a sum of volumes in rank-dependent order: equal to round-off
        np.testing.assert_allclose(other[1][:, 3:], outs[0][1][:, 3:], rtol=0, atol=1e-12)
    assert len(outs[0][0].strip().splitlines()) == 1 + 26    # header + notch + 25 micro-cracks


def test_restart_keeps_cuts_and_does_not_recut(run, plugin):
    base = block(20, 10, 4, DX, plugin=plugin)
    body = """
fix cut all peri/precut segment 10.5 -1 10.5 5.5 -1 4
compute dmg all damage/atom
compute sd all reduce sum c_dmg
fix 1 all nve
timestep 5e-8
thermo_style custom step c_sd f_cut[1]
thermo_modify format float %.12g
run 0
"""
    log1, wd = run(base + body + "write_restart r.bin\n")
    # restart files keep neither the lattice nor the pair coefficients of PERI
    restart = f"units si\natom_style peri\nplugin load {plugin}\nread_restart {wd / 'r.bin'}\n" \
              f"lattice sc {DX}\npair_style peri/pmb\n" + re.search(r"^pair_coeff.*$", base, re.M).group(0) + body
    log2, _ = run(restart)
    row = lambda log: re.findall(r"^\s+0\s+(\S+)\s+(\S+)", log, re.M)[-1]
    assert row(log1) == row(log2)
    assert float(row(log1)[1]) > 0
    assert "cracks cut" in log1 and "cracks cut" not in log2    # restored, not cut again


@pytest.mark.parametrize("mode", ["count", "ignore"])
def test_damage_modes_and_run_damage(lmp, plugin, mode):
    """Run damage f[2] equals (D - D0)/(1 - D0) with D from stock damage/atom (count), or D itself
    (ignore); bonds broken by a fast pull show up, cut bonds never do."""
    lmp.commands_string(block(20, 8, 4, DX, plugin=plugin, s0=0.002))
    lmp.commands_string(f"""
fix cut all peri/precut segment 10.5 -1 10.5 4 -1 4 damage {mode}
compute dmg all damage/atom
region left block INF 1.5 INF INF INF INF units lattice
group left region left
velocity left set -40 0 0 units box
fix pull left setforce 0 0 0
fix 1 all nve
timestep 5e-8
run 0
""")
    _, d0 = per_atom(lmp, "cut")
    order = np.argsort(lmp.numpy.extract_atom("id"))
    stock0 = lmp.numpy.extract_compute("dmg", LMP_STYLE_ATOM, 1)[order].copy()
    if mode == "count":
        np.testing.assert_allclose(stock0, d0[:, 0], atol=1e-12)
    else:
        assert np.all(stock0 == 0.0) and d0[:, 0].max() > 0.3
    lmp.command("run 60")
    _, d = per_atom(lmp, "cut")
    order = np.argsort(lmp.numpy.extract_atom("id"))
    stock = lmp.numpy.extract_compute("dmg", LMP_STYLE_ATOM, 1)[order].copy()
    expect = (stock - d[:, 0]) / (1 - d[:, 0]) if mode == "count" else stock
    assert d[:, 1].max() > 0.05                   # bonds did break during the run
    np.testing.assert_allclose(d[:, 1], expect, atol=1e-12)


def test_fix_order_and_later_runs_give_same_cuts(run, plugin):
    crack = "fix cut all peri/precut plane 8.5 4.5 2 1 1 0 0 0 1 5 8"
    tail = "\ncompute dmg all damage/atom\ncompute sd all reduce sum c_dmg\nthermo_style custom step c_sd\n" \
           "thermo_modify format float %.12g\nrun 0\n"
    lines = block(16, 10, 4, DX, plugin=plugin).splitlines()
    ipair = next(i for i, l in enumerate(lines) if l.startswith("pair_style"))
    before_pair = "\n".join(lines[:ipair] + [f"plugin load {plugin}", crack] + lines[ipair:-1])
    a = run(block(16, 10, 4, DX, plugin=plugin) + crack + tail)[0]
    b = run(before_pair + tail)[0]
    c = run(block(16, 10, 4, DX, plugin=plugin) + "run 0\n" + crack + tail)[0]
    d = run(block(16, 10, 4, DX, plugin=plugin) + crack + tail, extra=("-sf", "omp"))[0]
    val = lambda log: re.findall(r"^\s+0\s+(\S+)", log, re.M)[-1]
    assert float(val(a)) > 0
    assert val(a) == val(b) == val(c) == val(d)


BAD = [
    ("fix cut all peri/precut", "no crack"),
    ("fix cut all peri/precut bogus 1", "Unknown fix peri/precut keyword 'bogus'"),
    ("fix cut all peri/precut plane 1 2 3", "plane: needs 11"),
    ("fix cut all peri/precut plane 1 2 3 0 0 1 1 0 0 x 1", "plane: expects a number, not 'x'"),
    ("fix cut all peri/precut plane 1 2 3 0 0 1 1 0 0 0 1", "lengths must be positive"),
    ("fix cut all peri/precut plane 1 2 3 0 0 1 1 0 0 -2 1", "lengths must be positive"),
    ("fix cut all peri/precut plane 1 2 3 0 0 0 1 0 0 1 1", "normal is the zero vector"),
    ("fix cut all peri/precut plane 1 2 3 0 0 1 1 0 1 1 1", "not perpendicular"),
    ("fix cut all peri/precut segment 1 1 1 1 0 2", "zero length"),
    ("fix cut all peri/precut segment 1 1 2 2 3 2", "zhi must be larger"),
    ("fix cut all peri/precut random count 3 region nowhere length 1 z 0 1 seed 1", "region nowhere does not exist"),
    ("fix cut all peri/precut random count 3 length 1 z 0 1 seed 1", "needs a region"),
    ("region r block 0 5 0 5 INF INF units lattice\n"
     "fix cut all peri/precut random count 3 region r z 0 1 seed 1", "needs length, z and seed"),
    ("region r block 0 5 0 5 INF INF units lattice\n"
     "fix cut all peri/precut random count 500 region r length 2 z 0 1 seed 1 spacing 2 attempts 2000",
     "count 500 cannot fit"),
    ("region r block 0 5 0 5 INF INF units lattice\n"    # fits the packing bound (11), not at random
     "fix cut all peri/precut random count 11 region r length 2 z 0 1 seed 1 spacing 2 attempts 2000",
     "placed"),
    ("fix cut all peri/precut file does-not-exist.txt", "cannot open crack file does-not-exist.txt"),
    ("fix cut all peri/precut damage maybe segment 1 1 2 2 0 1", "damage must be count or ignore"),
    ("fix cut all peri/precut units meters segment 1 1 2 2 0 1", "units must be box or lattice"),
    ("fix cut all peri/precut damage count segment 1 1 2 2 0 1 damage ignore", "damage: given twice"),
    ("fix cut all peri/precut every 5 segment 1 1 2 2 0 1 every 1", "every: given twice"),
    ("fix cut all peri/precut units lattice segment 1 1 2 2 0 1 units box", "units: given twice"),
]


@pytest.mark.parametrize("command,message", BAD, ids=[m for _, m in BAD])
def test_bad_input(fails, plugin, command, message):
    err = fails(block(8, 6, 3, DX, plugin=plugin) + command + "\nrun 0\n")
    assert message in err


@pytest.mark.parametrize("random, message", [
    ("count 100000000", "count 100000000 is above the most micro-cracks one population may have"),
    ("count 50 attempts 2000000000", "attempts 2000000000 is above the cap"),
    ("density 1e9", "is above the most micro-cracks one population may have"),
    ("count 0", "count must be positive"),
])
def test_unbounded_population_errors_at_once(fails, plugin, random, message):
    """A mistyped count or attempts used to run for hours without output; it now stops at once
    with an error naming the keyword (bounds in geometry/crack_population.h)."""
    t0 = time.monotonic()
    err = fails(block(8, 6, 3, DX, plugin=plugin) + "region r block 0 7 0 5 INF INF units lattice\n"
                f"fix cut all peri/precut random {random} region r length 1 z -1 3 seed 4\nrun 0\n")
    assert message in err
    assert time.monotonic() - t0 < 20.0


def test_crowded_population_gives_up_within_seconds(fails, plugin):
    """Long cracks that may not cross, far more than fit (no spacing, so no area bound): the cap
    on crack-to-crack checks ends it with an error within seconds."""
    t0 = time.monotonic()
    err = fails(block(8, 6, 3, DX, plugin=plugin) + "region r block 0 7 0 5 INF INF units lattice\n"
                "fix cut all peri/precut random count 1000000 region r length 6 z -1 3 seed 4\nrun 0\n")
    assert "gave up after" in err and "count 1000000" in err
    assert time.monotonic() - t0 < 30.0


def test_malformed_file_names_file_and_line(fails, plugin, tmp_path):
    f = tmp_path / "cracks.txt"
    f.write_text("# ok\nsegment 0 0 1 1 0 1\nsegment 0 0 1 one 0 1\n")
    err = fails(block(8, 6, 3, DX, plugin=plugin) + f"fix cut all peri/precut file {f}\nrun 0\n")
    assert str(f) in err and "line 3" in err and "'one'" in err


def test_wrong_pair_and_atom_style(fails, plugin):
    nopair = "\n".join(l for l in block(8, 6, 3, DX, plugin=plugin).splitlines() if not l.startswith("pair_"))
    assert "requires a peri pair style" in fails(nopair + "\npair_style zero 0.01\npair_coeff * *\n"
                                                 "fix cut all peri/precut segment 1 1 4 4 -1 4\nrun 0\n")
    atomic = f"units si\nlattice sc 0.002\nregion b block 0 4 0 4 0 4\ncreate_box 1 b\nplugin load {plugin}\n" \
             "fix cut all peri/precut segment 1 1 4 4 -1 4\n"
    assert "requires atom_style peri" in fails(atomic)


def test_warnings_for_useless_cracks(run, plugin):
    log, _ = run(block(8, 6, 3, DX, plugin=plugin) +
                 "fix cut all peri/precut segment 1.5 -1 1.5 3 -1 3 segment 100 100 101 101 0 1 "
                 "plane 3.5 2.1 1.1 1 0 0 0 1 0 0.1 0.1\nrun 0\n")
    warnings = re.findall(r"WARNING.*", log)
    assert any("1 crack(s) lie outside the body" in w for w in warnings)
    assert any("2 crack(s) cut no bond (first: 2 3)" in w for w in warnings)


@pytest.mark.parametrize("runs_before", [1, 2])
def test_bonds_broken_in_the_setup_evaluation_are_run_damage(lmp, plugin, runs_before):
    """The upper half of a block is moved away between runs, and a peri/precut fix is defined
    then: the next run's first (setup) force evaluation breaks the stretched bonds (on 4Jul2026
    always, on 29Sep2021 when an earlier run has set the critical stretch). Those bonds broke in
    the run: they are run damage, like bonds that break later, and not part of the cracks (cut
    bonds, `damage ignore`, are in neither)."""
    lmp.commands_string(block(10, 6, 3, DX, plugin=plugin) + "timestep 1e-7\n" + "run 0\n" * runs_before)
    lmp.commands_string("variable dy atom (y>0.005)*0.001\n"
                        "displace_atoms all move 0 v_dy 0 units box\n"
                        "fix m all peri/precut segment 0.5 -1 0.5 1.5 -1 3 damage ignore units lattice\n"
                        "compute d all damage/atom\ncompute sd all reduce sum c_d\n"
                        "compute rd all reduce sum f_m[2]\n"
                        "thermo_style custom step c_sd c_rd\nrun 2\n")
    total = lmp.extract_compute("sd", LMP_STYLE_GLOBAL, 0)
    run_damage = lmp.extract_compute("rd", LMP_STYLE_GLOBAL, 0)
    assert total > 10.0                            # the pull broke bonds across the plane
    assert run_damage == pytest.approx(total, rel=1e-12)    # all of them in the run


def test_runs_that_skip_the_set_up_are_refused(fails, plugin):
    """run_style respa never calls the hooks in which precut cuts (and peri/timestep measures): it
    used to run on without the cracks and without the time-step guard."""
    crack = "fix cut all peri/precut plane 4.5 3 1 1 0 0 0 1 0 3 3\n"
    base = block(8, 6, 3, DX, plugin=plugin)
    assert "Fix peri/precut does not support run_style respa" in \
        fails(base + "run_style respa 2 2\n" + crack + "run 1\n")
    assert "Fix peri/timestep does not support run_style respa" in \
        fails(base + "run_style respa 2 2\nfix dtc all peri/timestep set 0.25\nrun 1\n")



def test_a_fix_defined_between_runs_warns_about_pre_no(run, plugin):
    """LAMMPS calls no method of a fix defined between runs until a run's set-up, so a following
    `run N pre no` leaves its cracks uncut: the fix says so when it is defined."""
    crack = "fix cut all peri/precut plane 4.5 3 1 1 0 0 0 1 0 3 3\n"
    log = run(block(8, 6, 3, DX, plugin=plugin) + "run 1\n" + crack + "run 1 pre no\n")[0]
    assert "Fix peri/precut cut is defined after a run" in log and "'pre no'" in log
    log = run(block(8, 6, 3, DX, plugin=plugin) + crack + "run 1\n")[0]
    assert "defined after a run" not in log


def test_axes_of_any_scale_cut_the_same_bonds(run, plugin):
    """An in-plane axis 0 1e200 0 is the axis 0 1 0: its square overflowed, the axis became the
    zero vector and the rectangle lost its size limits (1,368 bonds cut instead of 88)."""
    counts = []
    for axis, normal in (("0 1 0", "1 0 0"), ("0 1e200 0", "1 0 0"), ("0 1e-200 0", "1e200 0 0")):
        log = run(block(10, 10, 4, DX, plugin=plugin) +
                  f"fix cut all peri/precut plane 4.5 4.5 1.5 {normal} {axis} 3 2\n"
                  "thermo_style custom step f_cut[1]\nrun 0\n")[0]
        counts.append(float(re.findall(r"^\s+0\s+(\S+)", log, re.M)[-1]))
    assert counts[0] > 0
    assert counts[1] == counts[0] and counts[2] == counts[0]


def test_a_body_moved_before_the_first_run_warns(run, plugin):
    """The cracks are placed on PERI's reference positions (where the atoms were created); PERI
    builds the bonds from the positions at the first run. A displace_atoms in between used to move
    the body away from its cracks without a word."""
    crack = "fix cut all peri/precut plane 4.5 3 1 1 0 0 0 1 0 3 3\n"
    log = run(block(8, 6, 3, DX, plugin=plugin) + "displace_atoms all move 1.3 0 0 units lattice\n" +
              crack + "run 0\n")[0]
    assert "the atoms moved by up to 0.0026 between their creation and the first run" in log
    assert "between their creation" not in run(block(8, 6, 3, DX, plugin=plugin) + crack + "run 0\n")[0]


@pytest.mark.parametrize("command, message", [
    # a segment whose length overflows used to be called a non-finite value
    ("fix cut all peri/precut segment -1e308 0 1e308 0 0 1 units box", "segment length overflows"),
    # a region may be called units: it is not the units keyword
    ("region units block 0 5 0 5 INF INF units lattice\n"
     "fix cut all peri/precut random count 3 region units length 1 z 0 1 seed 1 units lattice", None),
])
def test_messages_say_what_is_wrong(fails, run, plugin, command, message):
    deck = block(8, 6, 3, DX, plugin=plugin) + command + "\nrun 0\n"
    if message is None:
        run(deck)
    else:
        assert message in fails(deck)


def test_crack_files_that_are_no_text_or_no_file(fails, plugin, tmp_path):
    """A binary file was reported as "unknown crack kind '" (cut at its NUL byte), a directory as
    defining no crack."""
    binary = tmp_path / "cracks.bin"
    binary.write_bytes(b"segment 1 1 2 2 0 1\n\x00\x01\x02")
    assert "is not a text file (control byte 0 at offset 20)" in \
        fails(block(8, 6, 3, DX, plugin=plugin) + f"fix cut all peri/precut file {binary}\nrun 0\n")
    assert "cannot read crack file" in \
        fails(block(8, 6, 3, DX, plugin=plugin) + f"fix cut all peri/precut file {tmp_path}\nrun 0\n")


def test_removing_the_first_precut_fix_says_so(run, plugin):
    """After an unfix of the first precut fix the next one owns the run damage; the warning used to
    speak of a restart that never happened."""
    two = ("fix a all peri/precut plane 2.5 3 1 1 0 0 0 1 0 3 3\n"
           "fix b all peri/precut plane 5.5 3 1 1 0 0 0 1 0 3 3\nrun 0\nunfix a\nrun 0\n")
    log = run(block(8, 6, 3, DX, plugin=plugin) + two)[0]
    assert "Fix peri/precut b: the first peri/precut fix was removed (unfix)" in log
    assert "before the restart" not in log
