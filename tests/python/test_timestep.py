"""fix peri/timestep: the Silling-Askari limit of the actual bond families (against the lattice tool
and a brute-force sum over the particles), the guard, `set`, the non-finite stop, MPI, restart."""
import math
import re

import numpy as np
import pytest

from pericrack.analysis import timestep as st

from peri_setup import E, RHO, block, micromodulus

DX = 0.002


def deck(plugin, n=10, boundary="s s s", ratio=3.015, fix="", s0=0.01, **kw):
    return block(n, n, n, DX, plugin=plugin, boundary=boundary, ratio=ratio, s0=s0, **kw) + \
        f"fix dtc all peri/timestep {fix}\n"


THERMO = "thermo_style custom step dt time f_dtc[1] f_dtc[2] f_dtc[3]\nthermo_modify format float %.17g\n"


def thermo_rows(log):
    """(step, dt, time, dt_crit, ratio, atom) of every thermo line."""
    rows = re.findall(r"^\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$", log, re.M)
    return [tuple(float(v) for v in r) for r in rows]


@pytest.mark.parametrize("ratio", [2.0, 3.015, 4.0, 5.0])
def test_limit_matches_the_lattice_tool(run, plugin, ratio):
    """A periodic block: every particle has the interior family the tool enumerates."""
    n = 12 if ratio > 4.5 else 10
    log, _ = run(deck(plugin, n, "p p p", ratio) + THERMO + "run 0\n")
    dt_crit = thermo_rows(log)[-1][3]
    tool, _ = st.stable_timestep(DX, ratio, E, RHO)
    assert dt_crit == pytest.approx(tool, rel=1e-10)


def test_limit_is_the_brute_force_minimum_over_two_materials(run, plugin):
    """Two types with their own micromodulus, density and volume, a free surface: the fix's value
    against the Silling-Askari sum over every particle's neighbours within the horizon."""
    delta = 3.015 * DX
    c = {(1, 1): micromodulus(delta), (2, 2): 3.0 * micromodulus(delta), (1, 2): 1.7 * micromodulus(delta)}
    rho = {1: RHO, 2: 2500.0}
    vol = {1: DX ** 3, 2: 0.6 * DX ** 3}
    text = block(9, 8, 7, DX, plugin=plugin).replace("create_box 1 box", "create_box 2 box")
    text = text.replace(f"set group all density {RHO}\n", "")
    text = text.replace(f"set group all volume {DX ** 3}\n", "")
    text = re.sub(r"pair_coeff \* \* .*\n", "", text)
    text += "region r2 block 4.5 INF INF INF INF INF units lattice\nset region r2 type 2\n"
    text += "group t1 type 1\ngroup t2 type 2\n"
    for t in (1, 2):
        text += f"set group t{t} density {rho[t]}\nset group t{t} volume {vol[t]}\n"
    for (a, b), cc in c.items():
        text += f"pair_coeff {a} {b} {cc:.12e} {delta:.12e} 0.01 0.0\n"
    text += "fix dtc all peri/timestep\n" + THERMO
    text += "dump d all custom 1 atoms.txt id type x y z\ndump_modify d sort id format float %.17g\nrun 0\n"
    log, d = run(text)
    dt_crit = thermo_rows(log)[-1][3]
    binding = int(thermo_rows(log)[-1][5])

    a = np.loadtxt(d / "atoms.txt", skiprows=9)
    ids, types, x = a[:, 0].astype(int), a[:, 1].astype(int), a[:, 2:5]
    r = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    scale = np.where(np.abs(r - delta) <= 0.5 * DX, (delta + 0.5 * DX - r) / DX, 1.0)
    inside = (r > 0) & (r <= delta)
    cc = np.vectorize(lambda p, q: c[(min(p, q), max(p, q))])(types[:, None], types[None, :])
    vj = np.vectorize(vol.get)(types)[None, :]
    k = np.where(inside, cc * vj * scale / np.where(r > 0, r, 1.0), 0.0).sum(axis=1)
    dt_each = np.sqrt(2 * np.vectorize(rho.get)(types) / k)
    assert dt_crit == pytest.approx(dt_each.min(), rel=1e-10)
    assert dt_each[ids == binding][0] == pytest.approx(dt_crit, rel=1e-10)
    # the stiffer, lighter type binds, and only its fully surrounded particles
    assert types[ids == binding][0] == 2


def test_guard_stops_a_run_above_the_limit(fails, plugin):
    tool, _ = st.stable_timestep(DX, 3.015, E, RHO)
    msg = fails(deck(plugin) + f"fix 1 all nve\ntimestep {1.05 * tool}\nrun 10\n")
    assert "above limit 1" in msg and "1.05" in msg and "Silling-Askari" in msg


def test_warn_action_and_a_higher_limit_let_it_run(run, plugin):
    tool, _ = st.stable_timestep(DX, 3.015, E, RHO)
    log, _ = run(deck(plugin, fix="action warn") + f"fix 1 all nve\ntimestep {1.05 * tool}\nrun 5\n")
    assert any("above limit 1" in w for w in re.findall(r"WARNING.*", log))
    log, _ = run(deck(plugin, fix="limit 1.2") + f"fix 1 all nve\ntimestep {1.05 * tool}\nrun 5\n")
    assert "above limit" not in log and "allowed by limit 1.2" in log
    log, _ = run(deck(plugin, fix="limit 1.2") + f"fix 1 all nve\ntimestep {0.95 * tool}\nrun 5\n")
    assert "WARNING" not in log


def test_set_takes_the_time_step_and_keeps_the_elapsed_time(run, plugin):
    """`set F`: dt = F x the limit from the first step; the time before the change is kept."""
    text = block(10, 10, 10, DX, plugin=plugin) + "fix 1 all nve\ntimestep 1e-8\n" + \
        "fix dtc all peri/timestep\n" + THERMO + "thermo 10\nrun 10\n" + \
        "fix dtc all peri/timestep set 0.5\nrun 10\n"
    log, _ = run(text)
    rows = thermo_rows(log)
    dt_crit = rows[-1][3]
    assert rows[-1][1] == pytest.approx(0.5 * dt_crit, rel=1e-14)
    assert rows[-1][4] == pytest.approx(0.5, rel=1e-14)
    assert rows[-1][2] == pytest.approx(10 * 1e-8 + 10 * 0.5 * dt_crit, rel=1e-12)
    assert "time step set to" in log


def energy(run, plugin, frac, steps, limit=1.0, extra="finite 0"):
    """Total energy of a periodic block with every mode excited, run at frac x the fix's limit."""
    text = deck(plugin, 10, "p p p", s0=1.0, fix=f"set {frac} limit {limit} {extra}") + f"""
velocity all create 1e20 4928 dist gaussian
fix 1 all nve
thermo {steps // 10}
thermo_style custom step etotal
thermo_modify format float %.6g lost ignore
run {steps}
"""
    log, _ = run(text)
    return [float(v) for v in re.findall(r"^\s+\d+\s+(\S+)\s*$", log, re.M)]


@pytest.mark.parametrize("frac,stable", [(0.9, True), (1.8, True), (2.2, False), (3.0, False)])
def test_stable_below_the_limit_unstable_well_above(run, plugin, frac, stable):
    """The limit is sufficient and not far from the real one: a periodic block with every mode
    excited stays bounded up to 1.8 x it and blows up from 2.2 x (a scan of this deck put the
    edge between 1.9 x, energy at most 2.0 x its start, and 2.0 x, 1.8e12 x)."""
    e = energy(run, plugin, frac, 1000, limit=4.0)
    if stable:
        assert len(e) == 11 and max(e) < (1.2 if frac < 1 else 3.0) * e[0]
    else:
        assert len(e) < 11 or not all(math.isfinite(v) for v in e) or max(e) > 100 * e[0]


def test_speed_stops_a_run_that_goes_unstable(run, fails, plugin):
    """The thermal velocities of this block are about 4e-4 m/s: a 0.01 m/s bound never triggers
    while the run is stable, and stops the unstable one long before anything is non-finite."""
    e = energy(run, plugin, 0.9, 400, extra="speed 0.01")
    assert len(e) == 11 and max(e) < 1.2 * e[0]
    text = deck(plugin, 10, "p p p", s0=1.0, fix="set 3.0 limit 4 speed 0.01") + \
        "velocity all create 1e20 4928 dist gaussian\nfix 1 all nve\nrun 400\n"
    assert "has gone unstable" in fails(text)


def test_non_finite_state_stops_before_it_is_written(fails, plugin, tmp_path):
    """An infinite velocity at the start, and an infinite force appearing at step 3: the run
    stops naming the atom, and the dump written every step never holds inf or nan."""
    base = block(6, 6, 6, DX, plugin=plugin) + "fix dtc all peri/timestep\nfix 1 all nve\ntimestep 1e-7\n"
    msg = fails(base + "variable vx atom (id==7)*1e300*1e10\nvelocity all set v_vx 0 0\n"
                "dump d all custom 1 dump.txt id x vx fx\nrun 5\n")
    assert "non-finite position or velocity of atom 7 at step 0" in msg
    msg = fails(base + "variable fx atom (id==11)*(step>=3)*1e300*1e10\nfix push all addforce v_fx 0 0\n"
                "dump d all custom 1 dump.txt id x vx fx\nrun 6\n")
    assert "of atom 11 at step 3" in msg
    for p in tmp_path.glob("err*/dump.txt"):
        assert not re.search(r"nan|inf", p.read_text(), re.I)


def test_two_ranks_measure_what_one_does(run, plugin):
    text = deck(plugin, 12) + THERMO + "run 0\n"
    serial = thermo_rows(run(text)[0])[-1]
    par = thermo_rows(run(text, nprocs=2)[0])[-1]
    assert par[3] == pytest.approx(serial[3], rel=1e-13)


def test_restart_keeps_the_limit_of_the_intact_families(run, plugin):
    """After a restart the limit of the first families stays, even if the restarted fix looks at
    particles whose own limit is larger (here: only the corner particles)."""
    text = deck(plugin) + THERMO + "fix 1 all nve\ntimestep 1e-8\nrun 5\nwrite_restart r.bin\n"
    log, d = run(text)
    first = thermo_rows(log)[-1][3]
    delta = 3.015 * DX
    again = f"""plugin load {plugin}
read_restart {d / 'r.bin'}
lattice sc {DX}
pair_coeff * * {micromodulus(delta):.10e} {delta:.10e} 0.01 0.0
region corner block INF 1.5 INF 1.5 INF 1.5 units lattice
group corner region corner
fix dtc corner peri/timestep
fix 1 all nve
{THERMO}
run 5
"""
    log, _ = run(again)
    assert thermo_rows(log)[-1][3] == pytest.approx(first, rel=1e-14)
    # without the restart the corner alone has a larger limit (fewer bonds): the test can fail
    alone = deck(plugin).replace("fix dtc all", "region corner block INF 1.5 INF 1.5 INF 1.5 units "
                                 "lattice\ngroup corner region corner\nfix dtc corner") + THERMO + "run 0\n"
    assert thermo_rows(run(alone)[0])[-1][3] > 1.2 * first


@pytest.mark.parametrize("args,message", [
    ("set -1", "set must be a positive fraction"),
    ("set 0", "set must be a positive fraction"),
    ("limit 0", "limit must be positive"),
    ("limit nan", "instead of 'nan'"),
    ("limit 1e400", "limit must be positive"),
    ("action stop", "action must be error or warn"),
    ("finite -2", "finite must be >= 0"),
    ("speed 0", "speed must be positive"),
    ("set 1.5", "above its own limit"),
    ("set", "needs a value"),
    ("every 3", "Unknown fix peri/timestep keyword 'every'"),
    ("set 0.5 set 0.4", "set: given twice"),
    ("limit 2 action warn limit 3", "limit: given twice"),
    ("action warn action error", "action: given twice"),
])
def test_bad_input(fails, plugin, args, message):
    from conftest import host_date
    if "1e400" in args and host_date() >= 20250204:    # newer hosts stop at the number themselves
        message = "Floating point number 1e400 in input script or data file is out of range"
    assert message in fails(deck(plugin, fix=args) + "run 0\n")


def test_refuses_lattice_none(fails, plugin):
    """With lattice none 1.0 the bound would take a 1 m lattice constant (partial volumes of
    every bond wrong, a far too large step): refused, naming what is needed."""
    msg = fails(deck(plugin) + "lattice none 1.0\nrun 0\n")
    assert "Fix peri/timestep requires a lattice command giving the particle spacing" in msg


def test_requires_a_pmb_or_lps_pair_style(fails, plugin):
    text = deck(plugin).replace("pair_style peri/pmb", "pair_style peri/ves")
    text = re.sub(r"pair_coeff \* \* (\S+) (\S+) (\S+) (\S+)", r"pair_coeff * * 1.4e11 7.6e10 \2 \3 \4 0.5 1e-6", text)
    msg = fails(text + "run 0\n")
    assert "requires pair_style peri/pmb" in msg and "peri/lps" in msg and "not of peri/ves" in msg


def test_set_is_checked_by_the_impactor_penalty_guard(fails, plugin, run):
    """A penalty stiff enough to allow 1e-8 s but not 0.9 x the PD limit: the impactor's own
    guard sees the time step that `set` chooses."""
    imp = ("fix imp all peri/impactor cylinder axis z center 0.009 0.009 0.03 radius 0.005 "
           "length 0.01 mass 1.0 velocity 0 0 -1 contact penalty 1e18 units box\n")
    base = block(10, 10, 10, DX, plugin=plugin) + "fix 1 all nve\ntimestep 1e-8\n" + imp
    run(base + "run 2\n")
    msg = fails(base + "fix dtc all peri/timestep set 0.9\nrun 2\n")
    assert "too large for contact penalty" in msg


@pytest.mark.parametrize("style", ["peri/pmb/omp", "peri/pmb/fast"])
def test_same_limit_with_the_other_pmb_styles(run, plugin, style):
    text = deck(plugin, 10) + THERMO + "run 0\n"
    ref = thermo_rows(run(text)[0])[-1][3]
    other = text.replace("pair_style peri/pmb\n", f"pair_style {style}\n")
    if style == "peri/pmb/fast":    # the plugin's style must exist before the pair_style command
        other = f"plugin load {plugin}\n" + other
    else:
        other = "package omp 1\n" + other
    assert thermo_rows(run(other)[0])[-1][3] == pytest.approx(ref, rel=1e-14)


def test_a_step_changed_after_set_gets_the_right_advice(fails, plugin):
    """With `set F` the fix chooses the step itself; when another fix changes it later (fix
    dt/reset) above the limit, the error used to advise `set F` to a deck that has it."""
    from peri_setup import block
    deck = block(8, 6, 4, 0.002, plugin=plugin) + (
        "velocity all create 1e-6 7 dist gaussian\nfix 1 all nve\nfix dtc all peri/timestep set 0.5\n"
        "fix dtr all dt/reset 1 NULL NULL 1e-4 units box\nrun 5\n")
    msg = fails(deck)
    assert "above limit" in msg and "this fix set the step at the run's set-up (set 0.5)" in msg
    assert "peri/timestep set F" not in msg
