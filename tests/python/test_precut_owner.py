"""One owner of the pre-cut reference volume: several fix peri/precut act as one fix with all
their cracks; a redefined pair_style keeps the cuts."""
import re

import numpy as np
from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY

from peri_setup import block, HORIZON_RATIO
from test_precut import brute_force_damage, rect

DX = 0.002
CRACK_A = "segment 6.5 -1 6.5 4.3 -1 4"       # from the bottom edge, through the thickness
# (crack ends off the lattice's mid-points: no bond crosses exactly at an edge)
CRACK_B = "segment 13.5 8 13.5 3.7 -1 4"      # from the top edge
REF_A = rect(6.5 * DX, 1.65 * DX, 1.5 * DX, 1, 0, 0, 0, 1, 0, 5.3 * DX, 5 * DX)
REF_B = rect(13.5 * DX, 5.85 * DX, 1.5 * DX, 1, 0, 0, 0, 1, 0, 4.3 * DX, 5 * DX)


def sorted_by_id(lmp, values):
    return values[np.argsort(lmp.numpy.extract_atom("id"))].copy()


def pulled(lmp, plugin, fixes, steps):
    """A 20 x 8 x 4 block with weak bonds, its left end pulled fast: bonds break near the end."""
    lmp.commands_string(block(20, 8, 4, DX, plugin=plugin, s0=0.002))
    lmp.commands_string("\n".join(fixes) + f"""
compute dmg all damage/atom
compute tip all crack/tip seed 0 4 2 damage run units lattice
region left block INF 1.5 INF INF INF INF units lattice
group left region left
velocity left set -40 0 0 units box
fix pull left setforce 0 0 0
fix 1 all nve
timestep 5e-8
thermo_style custom step c_tip[4] c_tip[7]
run {steps}
""")
    run_dmg = {f.split()[1]: sorted_by_id(lmp, lmp.numpy.extract_fix(f.split()[1], LMP_STYLE_ATOM,
                                                                      LMP_TYPE_ARRAY))
               for f in fixes}
    total = sorted_by_id(lmp, lmp.numpy.extract_compute("dmg", LMP_STYLE_ATOM, 1))
    tip = lmp.numpy.extract_compute("tip", 0, 1)[[3, 6]].copy()
    return run_dmg, total, tip


def test_two_fixes_act_as_one_with_both_cracks(lmp, plugin):
    """Run damage, crack/tip and damage/atom are those of one fix holding both cracks; before any
    bond breaks, every fix's run damage is exactly zero (failed before: the first fix counted the
    second's cuts as run damage, and crack/tip subtracted the first fix's cuts twice)."""
    import lammps
    one = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    d1, t1, tip1 = pulled(one, plugin, [f"fix ab all peri/precut {CRACK_A} {CRACK_B}"], 0)
    one.close()
    d0, t0, tip0 = pulled(lmp, plugin, [f"fix a all peri/precut {CRACK_A}",
                                        f"fix b all peri/precut {CRACK_B}"], 0)
    assert np.all(d0["a"][:, 1] == 0.0) and np.all(d0["b"][:, 1] == 0.0)
    np.testing.assert_allclose(t0, t1, rtol=0, atol=1e-14)
    np.testing.assert_allclose(d0["a"][:, 0] + d0["b"][:, 0], d1["ab"][:, 0], rtol=0, atol=1e-14)
    assert tip0[1] == 0 and tip1[1] == 0


def test_two_fixes_after_breaking(lmp, plugin):
    import lammps
    one = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    d1, t1, tip1 = pulled(one, plugin, [f"fix ab all peri/precut {CRACK_A} {CRACK_B}"], 60)
    one.close()
    d2, t2, tip2 = pulled(lmp, plugin, [f"fix a all peri/precut {CRACK_A}",
                                        f"fix b all peri/precut {CRACK_B}"], 60)
    assert d1["ab"][:, 1].max() > 0.05 and tip1[1] > 0       # bonds broke during the run
    for f in ("a", "b"):
        np.testing.assert_allclose(d2[f][:, 1], d1["ab"][:, 1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(t2, t1, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tip2, tip1)


def test_count_then_ignore_leaves_the_counted_cuts_in_damage_atom(lmp, plugin):
    """damage/atom with crack A counted and crack B ignored is 1 - intact / (all - cut by B), from a
    brute-force count of the bonds (failed before: the ignoring fix dropped A's cuts too)."""
    _, total, _ = pulled(lmp, plugin, ["fix a all peri/precut " + CRACK_A + " damage count",
                                       "fix b all peri/precut " + CRACK_B + " damage ignore"], 0)
    x0 = sorted_by_id(lmp, lmp.numpy.extract_atom("x0"))
    cutoff = HORIZON_RATIO * DX
    fa, na = brute_force_damage(x0, [REF_A], cutoff)       # fractions of each atom's bonds
    fb, nb = brute_force_damage(x0, [REF_B], cutoff)
    assert na > 50 and nb > 50
    expect = 1.0 - (1.0 - fa - fb) / (1.0 - fb)            # one volume for all: counts = volumes
    np.testing.assert_allclose(total, expect, rtol=0, atol=1e-12)
    assert total.max() > 0.3


def test_redefined_pair_style_keeps_the_cuts(run, plugin):
    """A new pair_style (another style: the same one is only re-read) rebuilds PERI's bond families; the cracks are cut again, with a warning
    (failed before: every cut was silently gone)."""
    base = block(20, 8, 4, DX, plugin=plugin)
    coeff = re.search(r"^pair_coeff.*$", base, re.M).group(0)
    log, _ = run(base + f"""
fix a all peri/precut {CRACK_A}
fix b all peri/precut {CRACK_B} damage ignore
compute dmg all damage/atom
compute sd all reduce sum c_dmg
compute tip all crack/tip seed 0 4 2 units lattice
thermo_style custom step c_sd c_tip[7]
thermo_modify format float %.12g
run 0
pair_style peri/pmb/fast
{coeff}
run 0
""")
    sums = [float(v) for v in re.findall(r"^\s+0\s+(\S+)\s+\S+\s*$", log, re.M)]
    assert len(sums) == 2 and sums[0] > 1.0
    assert sums[1] == sums[0]
    assert any("bond families were rebuilt" in w for w in re.findall(r"WARNING.*", log))
