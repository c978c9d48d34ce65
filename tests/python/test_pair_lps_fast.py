"""pair_style peri/lps/fast against stock peri/lps: the same run bit for bit (positions,
velocities, forces, damage, energy and pressure) with breaking, pre-cut cracks, contact and
several ranks; restart; the pericrack styles on it; bad input."""
import numpy as np
import pytest

from peri_setup import lps_block
from test_pair_fast import impact, snapshots, thermo_rows

DX = 0.002


def deck(plugin, style="peri/lps/fast", nx=16, ny=8, nz=4, s0=0.002, **kw):
    """A brittle LPS block (nu = 0.3) with the plugin loaded first."""
    return f"plugin load {plugin}\n" + lps_block(nx, ny, nz, DX, style=style, s0=s0, **kw)


def both(run, plugin, body, nprocs=1, **kw):
    """The same deck under stock peri/lps and peri/lps/fast: (log, dumps) of each."""
    out = []
    for style in ("peri/lps", "peri/lps/fast"):
        log, wd = run(deck(plugin, style, **kw) + body, nprocs=nprocs)
        out.append((log, snapshots(wd)))
    return out


def assert_identical(stock, fast):
    (log_s, snap_s), (log_f, snap_f) = stock, fast
    assert len(snap_s) == len(snap_f) > 1
    for a, b in zip(snap_s, snap_f):
        assert a.shape == b.shape
        assert np.array_equal(a, b), f"largest difference {np.abs(a - b).max():.3g}"
    assert thermo_rows(log_s) == thermo_rows(log_f)


@pytest.mark.parametrize("nprocs", [1, 2, 4])
def test_an_impact_that_breaks_bonds_is_stock_bit_for_bit(run, plugin, nprocs):
    """An impact on a brittle block: every 10 steps the same x, v, f and damage, and the same
    energy and pressure in thermo, as stock peri/lps; bonds do break."""
    stock, fast = both(run, plugin, impact(60, v=60.0, dump_every=10), nprocs=nprocs)
    assert_identical(stock, fast)
    assert fast[1][-1][:, 10].max() > 0.05


def test_a_precut_crack_and_contact_as_stock(run, plugin):
    """A pre-cut plane (the weighted volume summed again over the intact bonds) and a crushing
    impact whose atoms come into contact: as stock, bit for bit."""
    cut = "fix cut all peri/precut plane 8.5 0 0 1 0 0 0 1 0 100 100 wvolume intact\n"
    stock, fast = both(run, plugin, impact(40, v=400.0, dump_every=10, extra=cut))
    assert_identical(stock, fast)


def test_a_periodic_body_and_two_volumes_as_stock(run, plugin):
    """Periodic in y (bonds across the boundary, the minimum image each step) with two particle
    volumes: as stock, bit for bit, on 2 ranks."""
    body = f"region half block INF INF INF 3.5 INF INF units lattice\nset region half volume {0.9 * DX ** 3:.10e}\n"
    stock, fast = both(run, plugin, body + impact(40, v=60.0, dump_every=10), nprocs=2, ny=10, boundary="s p s")
    assert_identical(stock, fast)


def test_energy_and_timestep_on_it_as_on_stock(run, plugin):
    """fix peri/energy (the LPS strain energy) and fix peri/timestep (the LPS bound) read the same
    body from peri/lps/fast as from peri/lps: the same thermo output, bit for bit."""
    extra = "fix en all peri/energy\nfix dt all peri/timestep\n"
    body = impact(30, v=60.0, dump_every=10, extra=extra).replace(
        "thermo_style custom step pe ke c_sd press", "thermo_style custom step pe ke c_sd press f_en[1] f_en[2] f_en[3] dt")
    stock, fast = both(run, plugin, body)
    assert_identical(stock, fast)
    assert any(row[5] > 0.0 for row in thermo_rows(fast[0]))    # a strain energy


def test_crack_tip_on_it_as_on_stock(run, plugin):
    """test_crack_tip.py's opening crack under LPS: compute crack/tip gives the same rows (tip,
    length, speed, initiation and edge) with peri/lps/fast as with peri/lps."""
    import test_crack_tip as tc
    from test_lps import as_lps
    text = as_lps(tc.opening_script(plugin)).replace("run 0\n", "fix dtc all peri/timestep\nrun 0\n", 1)
    _, wd_s = run(text)
    _, wd_f = run(f"plugin load {plugin}\n" + text.replace("pair_style peri/lps\n", "pair_style peri/lps/fast\n"))
    rows_s, rows_f = tc.rows(wd_s), tc.rows(wd_f)
    assert rows_s == rows_f and rows_f[-1]["n"] > 20


def test_a_restart_continues_on_another_rank_count(run, plugin):
    """write_restart mid-run, read_restart onto 2 ranks: the state of the uninterrupted run (the
    same broken bonds; positions to round-off, the atoms being in another order)."""
    from test_pair_fast import assert_same_state, last_snapshot
    pre = ("region hit block INF 2.5 INF INF INF INF units lattice\ngroup hit region hit\n"
           "velocity hit set -150 0 0 units box\ncompute dmg all damage/atom\nfix 1 all nve\n"
           "timestep 1.5e-7\nthermo 10\n")
    post = ("dump d all custom 30 dump.txt id x y z vx vy vz fx fy fz c_dmg\n"
            "dump_modify d sort id format float %.17g\nrun 30\n")
    _, wd_full = run(deck(plugin) + pre + "run 30\n" + post)
    _, wd_a = run(deck(plugin) + pre + "run 30\nwrite_restart r.bin\n")
    log_b, wd_b = run(f"plugin load {plugin}\nread_restart {wd_a / 'r.bin'}\nlattice sc {DX}\n"
                      "compute dmg all damage/atom\nfix 1 all nve\ntimestep 1.5e-7\nthermo 10\n" + post, nprocs=2)
    assert "peri/lps/fast: partners" in log_b
    a, b = last_snapshot(wd_full), last_snapshot(wd_b)
    assert a[:, 10].sum() > 1.0
    assert_same_state(a, b)


@pytest.mark.parametrize("change, message", [
    ("pair_style peri/lps/fast path grid", "takes no arguments, not path"),
    ("pair_coeff * * -1.0e11 7e10 0.006 0.002 0.0", "bulk modulus K must be positive and finite, not -1.0e11"),
    ("pair_coeff * * 1.0e11 7e10 0.006 0 0.0", "critical stretch s00 must be positive and finite, not 0"),
    ("pair_coeff * * 1.0e11 7e10 0.006", "Incorrect args for pair coefficients"),
])
def test_bad_input(fails, plugin, change, message):
    import re
    text = deck(plugin)
    if change.startswith("pair_style"):
        text = text.replace("pair_style peri/lps/fast\n", change + "\n")
    else:
        text = re.sub(r"^pair_coeff.*$", change, text, flags=re.M)
    assert message in fails(text + "run 0\n")
