"""pair_style peri/pmb/fast against stock peri/pmb: forces, bond breaking, precut, MPI, restart, errors."""
import os
import re

import numpy as np
import pytest

from peri_setup import block

DX = 0.002


def cpu_flags():
    """The flags of the first CPU in /proc/cpuinfo (or in the file PERICRACK_TEST_CPUINFO names,
    to try the skips on another machine's listing); empty where there is no flags line (ARM)."""
    try:
        text = open(os.environ.get("PERICRACK_TEST_CPUINFO", "/proc/cpuinfo")).read()
    except OSError:
        return set()
    m = re.search(r"^flags\s*:(.*)$", text, re.M)
    return set(m.group(1).split()) if m else set()


# the lattice-grid path runs only on CPUs with these (pair_peri_pmb_fast.cpp, init_style)
needs_avx512 = pytest.mark.skipif(not {"avx512f", "avx512vl"} <= cpu_flags(),
                                  reason="the lattice-grid path needs a CPU with avx512f and "
                                         "avx512vl (not among the /proc/cpuinfo flags)")


def deck(plugin, style="peri/pmb/fast", nx=16, ny=8, nz=4, **kw):
    """peri_setup.block with the plugin loaded first (the pair style comes from it) and `style`."""
    text = block(nx, ny, nz, DX, **kw)
    text = text.replace("pair_style peri/pmb\n", f"pair_style {style}\n")
    return f"plugin load {plugin}\n" + text


def impact(steps, v=40.0, dump_every=None, extra=""):
    """An impact-like start: a slab at the -x end thrown into the block, atoms dumped by ID."""
    every = dump_every or steps
    return f"""
region hit block INF 2.5 INF INF INF INF units lattice
group hit region hit
velocity hit set {v} 0 0 units box
variable vy atom 0.3*sin(x*900.0)
velocity all set NULL v_vy NULL units box
compute dmg all damage/atom
compute sd all reduce sum c_dmg
{extra}
fix 1 all nve
timestep 1.5e-7
thermo_style custom step pe ke c_sd press
thermo_modify format float %.15g
thermo {every}
dump d all custom {every} dump.txt id x y z vx vy vz fx fy fz c_dmg
dump_modify d sort id format float %.17g
run {steps}
"""


def last_snapshot(workdir):
    text = (workdir / "dump.txt").read_text()
    snap = text.split("ITEM: TIMESTEP")[-1]
    rows = snap.split("ITEM: ATOMS")[1].splitlines()[1:]
    return np.array([[float(v) for v in r.split()] for r in rows if r.strip()])


def snapshots(workdir):
    out = []
    for snap in (workdir / "dump.txt").read_text().split("ITEM: TIMESTEP")[1:]:
        rows = snap.split("ITEM: ATOMS")[1].splitlines()[1:]
        out.append(np.array([[float(v) for v in r.split()] for r in rows if r.strip()]))
    return out


def thermo_rows(log):
    """The thermo lines (after the column header, up to the run's "Loop time") as floats."""
    block = log.split("Step ")[-1].split("Loop time")[0].splitlines()[1:]
    # (lines of the log between them, such as `timing yes` messages, are not thermo rows)
    return [tuple(float(v) for v in line.split()[1:]) for line in block if line.split() and line.split()[0].isdigit()]


def assert_close(a, b, rel=1e-9):
    """Per column: |a - b| <= rel * max|column| (x, v, f and damage have very different scales)."""
    assert a.shape == b.shape
    assert np.array_equal(a[:, 0], b[:, 0])
    for c in range(1, a.shape[1]):
        scale = max(np.abs(a[:, c]).max(), np.abs(b[:, c]).max(), 1e-300)
        err = np.abs(a[:, c] - b[:, c]).max() / scale
        assert err <= rel, f"column {c}: relative deviation {err:.3g}"


def assert_same_state(a, b, rel=1e-8):
    """The same broken bonds (damage, column 10, to 1e-12) and the same state per column to rel."""
    assert np.abs(a[:, 10] - b[:, 10]).max() < 1e-12
    assert_close(a, b, rel=rel)


def compare_styles(run, plugin, body, nprocs=1, rel=1e-9, **kw):
    (log_s, wd_s) = run(deck(plugin, "peri/pmb", **kw) + body, nprocs=nprocs)
    (log_f, wd_f) = run(deck(plugin, "peri/pmb/fast", **kw) + body, nprocs=nprocs)
    return (log_s, wd_s), (log_f, wd_f)


def test_style_is_registered(lmp, plugin):
    lmp.command(f"plugin load {plugin}")
    assert lmp.has_style("pair", "peri/pmb/fast")


def test_forces_agree_with_stock_every_step(run, plugin):
    """x, v, f after each of the first 12 steps of an impact-like run: round-off only."""
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, impact(12, dump_every=1))
    ss, sf = snapshots(wd_s), snapshots(wd_f)
    assert len(ss) == len(sf) == 13
    for a, b in zip(ss, sf):
        assert_close(a, b, rel=1e-12)
    assert np.abs(ss[-1][:, 7:10]).max() > 0    # the test has forces to compare
    # potential energy and pressure (bond and contact tallies) at every thermo step
    rows_s, rows_f = thermo_rows(log_s), thermo_rows(log_f)
    assert len(rows_s) == len(rows_f) == 13
    for ts, tf in zip(rows_s, rows_f):
        assert ts[0] == pytest.approx(tf[0], rel=1e-11, abs=1e-30)
        assert ts[3] == pytest.approx(tf[3], rel=1e-10, abs=1e-3)
    assert rows_s[-1][0] != 0 and rows_s[-1][3] != 0


def test_breaking_gives_the_same_crack(run, plugin):
    """Fast impact on brittle material: the same bonds break (damage per atom) as with stock."""
    body = impact(60, v=-150.0)
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, body, s0=0.0015)
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert a[:, 10].sum() > 1.0    # bonds broke
    assert_same_state(a, b)


def test_breaking_with_alpha_and_contact(run, plugin):
    """alpha > 0 (s0 follows the stretch) and a hard impact with crack-face contact."""
    body = impact(80, v=-300.0)
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, body, s0=0.002, alpha=0.25)
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert a[:, 10].sum() > 1.0
    assert_same_state(a, b)


FIRST_STEP = """
velocity all ramp vx -200 200 x 0 0.03 units box
compute dmg all damage/atom
compute sd all reduce sum c_dmg
fix 1 all nve
timestep 1.5e-7
thermo_style custom step c_sd
thermo_modify format float %.15g
thermo 1
dump d all custom 1 dump.txt id x y z vx vy vz fx fy fz c_dmg
dump_modify d sort id format float %.17g
run 3
"""


@pytest.mark.parametrize("alpha", [0.0, 0.25])
def test_breaking_rule_of_the_host(run, plugin, alpha):
    """The first steps of a block pulled apart (every x bond stretched about 2 s00 in step 1), by
    the host's stock peri/pmb and by the fast pair: 29Sep2021 and 4Feb2025 break no bond in the
    first step (its critical stretch starts unbounded), 4Jul2026's minimum-stretch rule does with
    alpha = 0 (the critical stretch is s00 from the start); the fast pair breaks as stock does on
    every host, step by step."""
    from conftest import host
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, FIRST_STEP, s0=0.001, alpha=alpha)
    ss, sf = snapshots(wd_s), snapshots(wd_f)
    assert len(ss) == len(sf) == 4
    damage = [a[:, 10].sum() for a in ss]
    first = host()["breaks_on_first_step"] and alpha == 0.0
    assert (damage[1] > 0) == first, damage
    assert damage[3] > 0    # and bonds break by step 3 on every host
    for a, b in zip(ss, sf):
        assert_same_state(a, b, rel=1e-12)


def test_contact_list_is_short(lmp, run, plugin):
    """The fast pair's contacts are looked for only within the contact range (1.35 lattice spacings
    plus the skin), not the horizon as stock's: on 512 atoms 13x fewer pairs. 29Sep2021 and
    4Jul2026 cut the pair's neighbour list there (4Jul2026 drops a custom cutoff that is the
    smallest of all lists, unless another is smaller); 4Feb2025 cuts no list below the pair cutoff,
    so the pair copies the contact pairs out of its full list on each re-neighbouring."""
    from conftest import host
    pairs = {}
    for style in ("peri/pmb", "peri/pmb/fast"):
        lmp.command("clear")
        lmp.commands_string(deck(plugin, style, nx=8, ny=8, nz=8) + "fix 1 all nve\ntimestep 1e-7\nrun 2\n")
        nl = lmp.get_neighlist(lmp.find_pair_neighlist(style, reqid=0))
        pairs[style] = sum(nl.get(k)[1] for k in range(nl.size))
    # sc lattice, contact + skin below the face diagonal (1.41 spacings): only the 3 axis
    # neighbours of each atom towards +x, +y, +z are contact candidates
    contacts = 3 * 7 * 8 * 8
    assert pairs["peri/pmb"] > 10 * contacts, pairs
    log, _ = run(deck(plugin, "peri/pmb/fast timing yes", nx=8, ny=8, nz=8) + "fix 1 all nve\ntimestep 1e-7\nrun 2\n")
    copied = [int(n) for n in re.findall(r"peri/pmb/fast contacts: (\d+) candidate pairs", log)]
    if host()["cuts_short_lists"]:
        assert pairs["peri/pmb/fast"] == contacts and not copied, (pairs, copied)
    else:
        assert pairs["peri/pmb/fast"] == pairs["peri/pmb"] and copied and set(copied) == {contacts}, (pairs, copied)


def test_precut_same_crack(run, plugin):
    """fix peri/precut cuts before the first force evaluation; the run then breaks the same bonds."""
    extra = "fix cut all peri/precut segment 8.5 -1 8.5 4.5 -1 4"
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, impact(50, v=-120.0, extra=extra), s0=0.002)
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert "cracks cut" in log_f
    cut_s = re.search(r"cracks cut (\d+) bonds", log_s).group(1)
    assert cut_s == re.search(r"cracks cut (\d+) bonds", log_f).group(1) and int(cut_s) > 0
    assert_same_state(a, b)


def test_nonuniform_volume_and_periodic(run, plugin):
    """Non-uniform vfrac (full-horizon list, generic path) in a box periodic in y: as stock."""
    body = "set group all volume 7.9e-9\nregion odd block INF INF 2.5 4.5 INF INF units lattice\n" \
           "set region odd volume 8.1e-9\n" + impact(30, v=-120.0)
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, body, s0=0.002, boundary="s p s")
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert a[:, 10].sum() > 0.1
    assert_same_state(a, b)


@pytest.mark.parametrize("nprocs", [1, 2])
def test_nonuniform_volume_without_periodic_images(run, plugin, nprocs):
    """Two particle volumes (30 % apart) in a non-periodic body of one type: peri/pmb/fast must
    give the forces of stock peri/pmb (each bond with the volume of its far end), not those of
    one volume for all bonds. Half the block kicked, forces after each of 20 steps."""
    body = f"""
region heavy block 9.5 INF INF INF INF INF units lattice
set region heavy volume {1.3 * DX ** 3}
region kick block INF 9.5 INF INF INF INF units lattice
group kick region kick
velocity kick set 30 0 0 units box
fix 1 all nve
timestep 5e-8
dump d all custom 1 dump.txt id x y z vx vy vz fx fy fz
dump_modify d sort id format float %.17g
run 20
"""
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, body, nprocs=nprocs, nx=20, ny=15, nz=6)
    ss, sf = snapshots(wd_s), snapshots(wd_f)
    assert len(ss) == len(sf) == 21
    fmax = max(np.abs(a[:, 7:10]).max() for a in ss)
    assert fmax > 0
    worst = max(np.abs(a[:, 7:10] - b[:, 7:10]).max() for a, b in zip(ss, sf)) / fmax
    assert worst < 1e-10, f"forces differ from stock by {worst:.3g} of the largest force"
    for a, b in zip(ss, sf):
        assert_close(a, b, rel=1e-10)


def by_initial_position(snap):
    """Rows ordered by the lattice point each atom started on (IDs depend on the rank count);
    the ID column is replaced by that order so that assert_close can compare."""
    key = np.round(snap[:, -3:] / DX).astype(int)
    order = np.lexsort((key[:, 0], key[:, 1], key[:, 2]))
    out = snap[order, :-3].copy()
    out[:, 0] = np.arange(len(out))
    return out


def test_one_and_two_ranks_agree(run, plugin):
    """The same run on 1 and 2 ranks (atoms matched by their starting lattice point, since
    create_atoms numbers them per rank), and against stock on 2 ranks."""
    body = impact(50, v=-150.0).replace(
        "fix 1 all nve", "fix start all store/state 0 x y z\nfix 1 all nve").replace(
        "c_dmg\ndump_modify", "c_dmg f_start[1] f_start[2] f_start[3]\ndump_modify")
    log1, wd1 = run(deck(plugin, s0=0.0015) + body, nprocs=1)
    log2, wd2 = run(deck(plugin, s0=0.0015) + body, nprocs=2)
    a, b = by_initial_position(last_snapshot(wd1)), by_initial_position(last_snapshot(wd2))
    assert a[:, 10].sum() > 1.0
    assert_same_state(a, b)
    logs, wds = run(deck(plugin, "peri/pmb", s0=0.0015) + body, nprocs=2)
    assert_close(by_initial_position(last_snapshot(wds)), b, rel=1e-8)


@needs_avx512
@pytest.mark.parametrize("precision", ["mixed", "single"])
@pytest.mark.parametrize("nprocs", [2, 4])
def test_mixed_precision_on_more_ranks(run, plugin, nprocs, precision):
    """precision mixed and single on 2 and 4 ranks against serial: the same crack and motion
    within single precision (atoms matched by their starting lattice point)."""
    body = impact(50, v=-150.0).replace(
        "fix 1 all nve", "fix start all store/state 0 x y z\nfix 1 all nve").replace(
        "c_dmg\ndump_modify", "c_dmg f_start[1] f_start[2] f_start[3]\ndump_modify")
    style = f"peri/pmb/fast precision {precision}"
    _, wd1 = run(deck(plugin, style, s0=0.0015) + body, nprocs=1)
    _, wdn = run(deck(plugin, style, s0=0.0015) + body, nprocs=nprocs)
    a, b = by_initial_position(last_snapshot(wd1)), by_initial_position(last_snapshot(wdn))
    assert a[:, 10].sum() > 1.0
    assert np.abs(a[:, 10] - b[:, 10]).sum() <= 0.02 * a[:, 10].sum()
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-6 * DX


@needs_avx512
@pytest.mark.parametrize("precision", ["mixed", "single"])
def test_restart_keeps_the_keywords(run, plugin, precision):
    """A restart written with precision mixed or single continues with it (the style's keywords
    are in the restart file), onto another rank count."""
    pre = "velocity all set -20 0 0 units box\nfix 1 all nve\ntimestep 1.5e-7\n"
    _, wd = run(deck(plugin, f"peri/pmb/fast precision {precision} path grid timing yes", s0=0.0015) + pre +
                "run 5\nwrite_restart r.bin\n")
    log, _ = run(f"plugin load {plugin}\nread_restart {wd / 'r.bin'}\nlattice sc {DX}\n" + pre + "run 5\n", nprocs=2)
    assert f"peri/pmb/fast: lattice grid, precision {precision}" in log


@needs_avx512
def test_keywords_changed_between_runs(run, plugin):
    """pair_style again between runs with another block and precision: the grid is laid out
    afresh for them (its tables are per block, the single kernel has site arrays of its own),
    so the run goes on as a run with those keywords from the start would after the same first
    part: double with block 64 for 10 steps, then single (same motion within single precision
    of one made double then single with the default block)."""
    body = impact(20, v=-150.0)
    coeff = [line for line in deck(plugin, s0=0.0015).splitlines() if line.startswith("pair_coeff")][0]
    first, second = body.replace("run 20", "run 10"), "run 10\n"
    switch = lambda style: f"pair_style {style}\n{coeff}\n"
    _, wd1 = run(deck(plugin, "peri/pmb/fast block 64", s0=0.0015) + first +
                 switch("peri/pmb/fast precision single timing yes") + second)
    _, wd2 = run(deck(plugin, "peri/pmb/fast", s0=0.0015) + first +
                 switch("peri/pmb/fast precision single block 4096 timing yes") + second)
    a, b = last_snapshot(wd1), last_snapshot(wd2)
    assert a[:, 10].sum() > 1.0
    assert np.abs(a[:, 10] - b[:, 10]).sum() <= 0.02 * a[:, 10].sum()
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-6 * DX


def test_reneighbouring_every_step(run, plugin):
    """The cache is rebuilt on every re-neighbouring; forcing one each step changes nothing."""
    body = impact(40, v=-150.0)
    _, wd1 = run(deck(plugin, s0=0.0015) + body)
    _, wd2 = run(deck(plugin, s0=0.0015) + "neigh_modify every 1 delay 0 check no\n" + body)
    assert_close(last_snapshot(wd1), last_snapshot(wd2), rel=1e-9)


def test_restart_continues_the_run(run, plugin):
    """write_restart mid-run, read_restart with the plugin loaded: the same end state."""
    pre = """
region hit block INF 2.5 INF INF INF INF units lattice
group hit region hit
velocity hit set -150 0 0 units box
compute dmg all damage/atom
fix 1 all nve
timestep 1.5e-7
thermo 10
"""
    post = """
dump d all custom 30 dump.txt id x y z vx vy vz fx fy fz c_dmg
dump_modify d sort id format float %.17g
run 30
"""
    log_full, wd_full = run(deck(plugin, s0=0.0015) + pre + "run 30\n" + post)
    log_a, wd_a = run(deck(plugin, s0=0.0015) + pre + "run 30\nwrite_restart r.bin\n")
    restart = f"plugin load {plugin}\nread_restart {wd_a / 'r.bin'}\nlattice sc {DX}\n" \
              "compute dmg all damage/atom\nfix 1 all nve\ntimestep 1.5e-7\nthermo 10\n" + post
    log_b, wd_b = run(restart)
    assert re.search(r"pair_style\s+peri/pmb/fast|peri/pmb/fast", log_b)
    a, b = last_snapshot(wd_full), last_snapshot(wd_b)
    assert a[:, 10].sum() > 1.0
    assert_same_state(a, b)


@pytest.mark.parametrize("change, message", [
    ("pair_style peri/pmb/fast 1.0", "unknown keyword 1.0"),
    ("pair_coeff * * 1.0 0.006 0.01", "Incorrect args for pair coefficients"),
])
def test_bad_input(fails, plugin, change, message):
    text = deck(plugin)
    if change.startswith("pair_style"):
        text = text.replace("pair_style peri/pmb/fast\n", change + "\n")
    else:
        text = re.sub(r"^pair_coeff.*$", change, text, flags=re.M)
    assert message in fails(text + "run 0\n")


def test_requires_atom_style_peri(fails, plugin):
    assert "requires atom style peri" in fails(f"""plugin load {plugin}
units si
atom_style atomic
lattice sc 0.002
region box block 0 4 0 4 0 4
create_box 1 box
create_atoms 1 box
mass 1 1.0
pair_style peri/pmb/fast
pair_coeff * * 1.0 0.006 0.01 0.0
run 0
""")


def test_refuses_lattice_none(fails, plugin):
    """lattice none 1.0 (also LAMMPS' default before any lattice command) would make PERI's
    lattice constant 1 m: the partial-volume factor and contact distance of a 2 mm body would be
    wrong by that scale. Refused, naming what is needed."""
    for lat in ("lattice none 1.0", f"lattice none {DX}"):
        msg = fails(deck(plugin) + lat + "\nrun 0\n")
        assert "Pair style peri/pmb/fast requires a lattice command giving the particle spacing" in msg
        assert "not lattice style none" in msg


def test_requires_cubic_lattice(fails, plugin):
    text = deck(plugin) + "lattice custom 0.002 a1 1 0 0 a2 0 1.5 0 a3 0 0 1 basis 0 0 0\nrun 0\n"
    assert "lattice identical in x, y, and z" in fails(text)


@pytest.mark.parametrize("path, keywords", [
    pytest.param("lattice grid", "", marks=needs_avx512),
    pytest.param("lattice grid", "path grid lookup gather", marks=needs_avx512),    # gathers
    ("bond cache", "path cache"),
    ("bond cache", "classes 0"),         # grid given up: the fallback of path auto
    ("general", "path generic"),
])
def test_every_path_agrees_with_stock(run, plugin, path, keywords):
    """The lattice-grid path (default on a lattice with one volume, AVX-512; r0 classes looked up
    by permutes or, beyond 32 per direction, gathers), the bond-cache path (without AVX-512, with
    `path cache`, or when the grid does not fit) and the general path against stock, every step,
    with breaking; the log names the path taken."""
    (log_s, wd_s) = run(deck(plugin, "peri/pmb", s0=0.0015) + impact(30, v=-150.0, dump_every=1))
    (log_f, wd_f) = run(deck(plugin, f"peri/pmb/fast {keywords} timing yes", s0=0.0015) +
                        impact(30, v=-150.0, dump_every=1))
    assert ("peri/pmb/fast cache: lattice grid of" in log_f) == (path == "lattice grid")
    assert f"peri/pmb/fast: {path}" in log_f
    ss, sf = snapshots(wd_s), snapshots(wd_f)
    assert ss[-1][:, 10].sum() > 1.0    # bonds broke
    for a, b in zip(ss, sf):
        assert_same_state(a, b, rel=1e-10)    # sums in another order, 30 steps of a hard impact


@needs_avx512
@pytest.mark.parametrize("precision", ["mixed", "single"])
def test_mixed_precision_is_the_same_physics(run, plugin, precision):
    """precision mixed (single-precision bonds, double sums) and single (single-precision
    displacements and per-site sums) against the double path on a hard impact with breaking:
    positions and velocities within single precision of the motion, the same bonds broken (up to a
    handful decided within rounding of the threshold), momentum and total energy as the double
    path. Under mixed the energy steps run the double kernel (its energy is peri/pmb's); under
    single every step runs the single kernel, which sums energy and virial itself: the thermo pe
    and press of the first rows (before the two runs' motions part) as the double path's."""
    body = impact(60, v=-150.0).replace("thermo 60", "thermo 10")
    log_d, wd_d = run(deck(plugin, "peri/pmb/fast", s0=0.0015) + body)
    log_m, wd_m = run(deck(plugin, f"peri/pmb/fast precision {precision} timing yes", s0=0.0015) + body)
    assert f"precision {precision}" in log_m
    steps = re.search(r"lattice-grid steps: (\d+) double, (\d+) mixed, (\d+) single", log_m)
    assert steps and int(steps.group(2 if precision == "mixed" else 3)) >= 50, log_m[-2000:]
    assert (int(steps.group(1)) > 0) == (precision == "mixed")    # the thermo rows' energy steps
    a, b = last_snapshot(wd_d), last_snapshot(wd_m)
    broken_d, broken_m = a[:, 10].sum(), b[:, 10].sum()
    assert broken_d > 1.0
    assert abs(broken_m - broken_d) <= 0.02 * broken_d
    # positions: to 1e-6 of the displacement scale; velocities to 1e-3 of their range
    disp = np.abs(a[:, 1:4] - np.round(a[:, 1:4] / DX) * DX).max()
    assert np.abs(a[:, 1:4] - b[:, 1:4]).max() < 1e-3 * disp + 1e-12
    assert np.abs(a[:, 4:7] - b[:, 4:7]).max() < 1e-2 * np.abs(a[:, 4:7]).max()
    # total energy and (nve, no walls) momentum: the thermo rows pe, ke as the double path's
    td, tm = thermo_rows(log_d), thermo_rows(log_m)
    for rd, rm in zip(td, tm):
        assert rm[0] + rm[1] == pytest.approx(rd[0] + rd[1], rel=1e-3)
    assert td[1][0] > 0.0
    for rd, rm in zip(td[1:3], tm[1:3]):    # steps 10 and 20: pe, press
        assert rm[0] == pytest.approx(rd[0], rel=1e-4)
        assert rm[3] == pytest.approx(rd[3], rel=1e-4)
    mom = lambda snap: snap[:, 4:7].sum(axis=0)
    assert np.abs(mom(b) - mom(a)).max() < 1e-6 * np.abs(a[:, 4:7]).sum()


@pytest.mark.parametrize("change, message", [
    ("path fastest", "path: must be auto, grid, cache or generic, not 'fastest'"),
    ("precision half", "precision: must be double, mixed or single, not 'half'"),
    ("precision", "precision: needs 1 value(s), got 0"),
    ("path cache precision mixed", "precision mixed needs the lattice-grid path"),
    ("path generic precision single", "precision single needs the lattice-grid path"),
    ("block 100", "block: must be a positive multiple of 16, not 100"),
    ("classes 65", "classes: must be 0 to 64, not 65"),
    ("speed max", "unknown keyword speed"),
    ("block 8", "block: must be an integer of at least 16, not 8"),
    ("classes x", "classes: expects an integer, not 'x'"),
    ("precision mixed precision double", "precision"),
])
def test_bad_keywords(fails, plugin, change, message):
    text = deck(plugin, f"peri/pmb/fast {change}")
    assert message in fails(text + "run 0\n")


def test_mixed_precision_warns_where_the_grid_cannot_go(run, plugin):
    """precision mixed with two particle volumes (the general path): a warning, then double."""
    body = "set group all volume 7.9e-9\nregion odd block INF INF 2.5 4.5 INF INF units lattice\n" \
           "set region odd volume 8.1e-9\nrun 0\n"
    log, _ = run(deck(plugin, "peri/pmb/fast precision mixed") + body)
    assert "precision mixed needs the lattice-grid path, which this run cannot take" in log
    assert "peri/pmb/fast: general bond cache" in log


def test_path_grid_refuses_what_it_cannot_do(fails, plugin):
    """path grid where only the general path applies (two volumes) stops with the reason."""
    body = "set group all volume 7.9e-9\nregion odd block INF INF 2.5 4.5 INF INF units lattice\n" \
           "set region odd volume 8.1e-9\nrun 0\n"
    msg = fails(deck(plugin, "peri/pmb/fast path grid") + body)
    assert "path grid needs" in msg


def test_per_atom_energy_and_stress(run, plugin):
    """pe/atom and stress/atom (per-atom tallies) as with stock, on the lattice-grid path."""
    extra = "compute pea all pe/atom\ncompute sa all stress/atom NULL pair\n" \
            "compute spe all reduce sum c_pea\ncompute ssa all reduce sum c_sa[1] c_sa[2] c_sa[6]"
    body = impact(10, extra=extra).replace("thermo_style custom step pe ke c_sd press",
                                           "thermo_style custom step pe ke c_sd press c_spe c_ssa[1] c_ssa[2] c_ssa[3]")
    body = body.replace("c_dmg\ndump_modify", "c_dmg c_pea c_sa[1] c_sa[5]\ndump_modify")
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, body)
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert np.abs(a[:, 11]).max() > 0 and np.abs(a[:, 12]).max() > 0
    assert_close(a, b, rel=1e-11)
    ts, tf = thermo_rows(log_s)[-1], thermo_rows(log_f)[-1]
    for c in (0, 3, 4, 5, 6, 7):
        assert ts[c] == pytest.approx(tf[c], rel=1e-10, abs=1e-3)


@needs_avx512
def test_grid_updates_on_two_ranks(run, plugin):
    """On 2 ranks atoms migrate at re-neighbourings: the grid is updated in place (not rebuilt)
    and the run still matches stock on 2 ranks."""
    body = "neigh_modify every 1 delay 0 check no\n" + impact(40, v=-150.0)
    log_f, wd_f = run(deck(plugin, "peri/pmb/fast timing yes", s0=0.0015) + body, nprocs=2)
    log_s, wd_s = run(deck(plugin, "peri/pmb", s0=0.0015) + body, nprocs=2)
    assert "lattice grid updated" in log_f
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert a[:, 10].sum() > 1.0
    assert_same_state(a, b)


def test_one_threshold_for_all_is_found_and_the_run_stays_stock(run, plugin):
    """alpha = 0: every atom breaks at s00, and the double kernel compares with that one value
    instead of loading the thresholds of both ends (timing yes counts those steps: on the hosts
    with the minimum-stretch rule every step, on the older ones while no atom has lost all its
    bonds); alpha > 0: the thresholds differ from atom to atom after the first step and are
    loaded. Either way the hard impact with breaking is stock's."""
    from conftest import host
    body = impact(30, v=-150.0)
    for alpha in (0.0, 0.25):
        log_f, wd_f = run(deck(plugin, "peri/pmb/fast path grid timing yes", s0=0.0015, alpha=alpha) + body)
        _, wd_s = run(deck(plugin, "peri/pmb", s0=0.0015, alpha=alpha) + body)
        m = re.search(r"lattice-grid steps: (\d+) double, (\d+) mixed, \d+ single; (\d+) of the double ones with one "
                      r"threshold for all", log_f)
        assert m, log_f[-2000:]
        double, one = int(m.group(1)), int(m.group(3))
        assert double >= 30
        if alpha == 0.0:
            assert one >= 20 and (one == double or not host()["smin_rule"]), (double, one)
        else:
            assert one <= 2, (double, one)
        a, b = last_snapshot(wd_s), last_snapshot(wd_f)
        assert a[:, 10].sum() > 1.0
        assert_same_state(a, b)


@pytest.mark.parametrize("nprocs", [1, 2])
def test_contact_of_lattice_neighbours_in_a_crushing_impact(run, plugin, nprocs):
    """A slab driven into the block at 600 m/s crushes the lattice by more than a tenth: axis
    neighbours come within the contact distance (0.9 r0). On the lattice grid these candidates are
    found from the site arrays, offset by offset (fastpair::grid_contact_sites), the contacts
    across the gap between two blocks from the list of the other candidates
    (test_contact_between_unbonded_blocks); here the run is stock's, on 1 and 2 ranks."""
    body = impact(60, v=600.0)
    log_s, wd_s = run(deck(plugin, "peri/pmb", s0=0.0015) + body, nprocs=nprocs)
    log_f, wd_f = run(deck(plugin, "peri/pmb/fast timing yes", s0=0.0015) + body, nprocs=nprocs)
    assert "lattice grid" in log_f
    m = re.search(r"contact \S+ s \((\d+) contact forces\)", log_f)
    assert m and int(m.group(1)) > 100, log_f[-2000:]    # (rank 0's)
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert_same_state(a, b)


def test_contact_between_unbonded_blocks(run, plugin):
    """Two blocks 4 spacings apart (no bonds across, beyond the horizon) thrown at each other:
    only the contact force stops them; as stock, and the contact did act. Re-neighbouring as soon
    as an atom moved half the skin (no dangerous builds), the premise of the short contact list
    (see the doc)."""
    body = """
neigh_modify delay 0 every 1 check yes
region gap block 6.5 9.5 INF INF INF INF units lattice
delete_atoms region gap
region left block INF 6.5 INF INF INF INF units lattice
group left region left
group right subtract all left
velocity left set 50 0 0 units box
velocity right set -50 0 0 units box
compute vl left reduce ave vx
fix 1 all nve
timestep 1.5e-7
thermo_style custom step pe ke c_vl
thermo_modify format float %.15g
thermo 500
dump d all custom 500 dump.txt id x y z vx vy vz fx fy fz
dump_modify d sort id format float %.17g
run 500
"""
    (log_s, wd_s), (log_f, wd_f) = compare_styles(run, plugin, body, s0=0.05)
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert thermo_rows(log_s)[-1][2] < 40.0    # the left block was slowed down by contact
    assert "Dangerous builds = 0" in log_f
    assert_close(a, b, rel=1e-9)


@needs_avx512
def test_an_atom_that_migrates_brings_bond_lengths_new_to_its_rank(run, plugin):
    """Twelve atoms a billionth of a metre off their lattice points (so their bonds have reference
    lengths no other bond has, as the rounding of the positions gives a large plate) cross the
    boundary of the 2 ranks in a compression of the block. The grid is updated in place, and
    their bonds to atoms that were local on neither rank must get the stiffness of their length:
    the run as stock peri/pmb's on 2 ranks."""
    body = """region p block 7.9 8.1 2.9 5.1 INF INF units lattice
group p region p
displace_atoms p random 1e-9 1e-9 1e-9 4711 units box
velocity all ramp vx 0.0 -1000.0 x -0.004 0.034 units box
compute dmg all damage/atom
fix 1 all nve
timestep 1.5e-7
neigh_modify every 1 delay 0 check no
dump d all custom 20 dump.txt id x y z vx vy vz fx fy fz c_dmg
dump_modify d sort id format float %.17g
run 20
"""
    def lmp_deck(style):
        text = deck(plugin, style, boundary="f f f", s0=0.5, extra_box=2)
        return text.replace("create_box", "processors 2 1 1\ncreate_box")

    log_f, wd_f = run(lmp_deck("peri/pmb/fast timing yes") + body, nprocs=2)
    log_s, wd_s = run(lmp_deck("peri/pmb") + body, nprocs=2)
    assert "lattice grid updated" in log_f
    a, b = last_snapshot(wd_s), last_snapshot(wd_f)
    assert a[:, 10].max() == 0.0                     # nothing broken
    assert_close(a, b, rel=1e-10)
