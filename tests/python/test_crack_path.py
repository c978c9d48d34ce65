"""compute crack/tip's path outputs against prescribed cracks: cracks made by cutting bonds
(fix peri/precut segments added between short runs) advance at a speed the test imposes, so the
measured continuous speed, jumps and branches have known answers."""
import math
import re

import numpy as np
import pytest

from peri_setup import E, RHO, block

DX = 0.002
NX, NY, NZ = 70, 12, 3
YC = 5.5                      # the crack line, between two rows of points (lattice units)
DT = 1e-7
NSTEP = 10                    # steps per sample: 1 us
NAMES = ["tipx", "tipy", "tipz", "length", "path", "speed", "n", "tinit", "tedge", "arc", "vcont",
         "veff", "lcont", "ljump", "njump", "nbranch", "nbranchpt", "cr"]


def prescribed(plugin, advance, samples, start=2.25, extra="", args="thickness z"):
    """A crack cut along y = YC from x = 0.5, growing by `advance` lattice units per sample (no
    segment ends on a lattice coordinate, where a bond crossing at the common end is cut by neither
    segment: see docs/reference/fix_peri_precut.md)."""
    s = block(NX, NY, NZ, dx=DX, plugin=plugin) + f"timestep {DT}\nfix 1 all nve\n" + extra
    s += f"fix c0 all peri/precut segment 0.5 {YC} {start} {YC} -1 {NZ} units lattice\nrun 0\n"
    s += (f"compute tip all crack/tip seed 0.5 {YC} 1 damage total direction 1 0 0 {args} "
          "units lattice\n")
    s += f"fix out all ave/time {NSTEP} 1 {NSTEP} c_tip[*] file tip.txt format \" %.17g\"\n"
    s += f"dump path all local {NSTEP} path.txt c_tip[1] c_tip[2] c_tip[3] c_tip[4]\n"
    x = start
    for k in range(samples):
        s += f"fix c{k + 1} all peri/precut segment {x} {YC} {x + advance} {YC} -1 {NZ} units lattice\n"
        s += f"run {NSTEP}\n"
        x += advance
    return s


def table(wd):
    rows = [l.split() for l in (wd / "tip.txt").read_text().splitlines() if l.strip() and not l.startswith("#")]
    return [dict(zip(["step"] + NAMES, map(float, r))) for r in rows]


def test_continuous_speed_is_the_imposed_one(run, plugin):
    # 0.4 spacings per microsecond: 800 m/s, below c_R (2.84 km/s): no jump
    samples, adv = 40, 0.4
    _, wd = run(prescribed(plugin, adv, samples))
    t = table(wd)
    v = adv * DX / (NSTEP * DT)
    last = t[-1]
    assert last["njump"] == 0 and last["ljump"] == 0
    # the continuous length is the cut's advance, to the lattice (one spacing at each end)
    assert last["lcont"] == pytest.approx(samples * adv * DX, abs=2 * DX)
    # mean continuous speed over the run: the imposed one within 2 spacings / run time
    mean = np.mean([r["vcont"] for r in t[1:]])
    assert mean == pytest.approx(v, abs=2 * DX / (samples * NSTEP * DT))
    # never above the imposed speed by more than one spacing per sample
    assert max(r["vcont"] for r in t) <= v + DX / (NSTEP * DT) + 1e-9
    assert last["nbranch"] == 1 and last["nbranchpt"] == 0
    # the crack path as local rows: the last polyline ends at the tip of the path, arc = length
    block_ = (wd / "path.txt").read_text().split("ITEM: TIMESTEP")[-1].splitlines()
    pts = np.array([list(map(float, l.split())) for l in block_[9:] if l.strip()])
    assert pts[-1, 3] == pytest.approx(last["arc"], rel=1e-12)
    assert np.all(np.abs(pts[:, 1] - pts[0, 1]) < 1.5 * DX)   # along the crack line


def test_fast_prescribed_crack_is_a_jump(run, plugin):
    # 2 spacings per microsecond = 4 km/s, faster than c_R: every advance is a jump
    _, wd = run(prescribed(plugin, 2.0, 8))
    last = table(wd)[-1]
    assert last["njump"] >= 6 and last["lcont"] <= 2 * DX
    assert last["ljump"] == pytest.approx(16 * DX, abs=2 * DX)


def test_coalescence_with_a_precut_crack_ahead(run, plugin):
    """A slow crack (400 m/s) reaches a pre-cut segment 12 spacings long, 3 spacings ahead: one jump
    of about its length, the rest continuous."""
    micro = f"fix m all peri/precut segment 15.3 {YC} 27.3 {YC} -1 {NZ} units lattice\n"
    _, wd = run(prescribed(plugin, 0.2, 80, extra=micro))
    t = table(wd)
    last = t[-1]
    assert last["njump"] == 1
    assert last["lcont"] >= 12 * DX                        # 13 spacings grown slowly before
    assert last["ljump"] == pytest.approx(12 * DX, abs=3 * DX)
    assert last["tipx"] >= 26 * DX                         # it reached the far end
    # the length found when the path appeared is neither; every later gain is one or the other
    first = next(r["arc"] for r in t if r["arc"] > 0)
    assert last["lcont"] + last["ljump"] == pytest.approx(last["arc"] - first, abs=1e-12)


def test_y_shaped_crack_has_two_branches(run, plugin):
    arms = (f"fix a1 all peri/precut plane 40 {YC + 4} 1 1 -1 0 0 0 1 {8 * math.sqrt(2)} 10 units lattice\n"
            f"fix a2 all peri/precut plane 40 {YC - 4} 1 1 1 0 0 0 1 {8 * math.sqrt(2)} 10 units lattice\n")
    s = prescribed(plugin, 0.5, 1, start=35.75, extra=arms, args="thickness z")
    _, wd = run(s)
    last = table(wd)[-1]
    assert last["nbranch"] == 2 and last["nbranchpt"] == 1
    _, wd = run(prescribed(plugin, 0.5, 1, start=35.75))
    assert table(wd)[-1]["nbranch"] == 1


def test_rayleigh_speed_of_the_material(run, plugin):
    _, wd = run(prescribed(plugin, 0.4, 1))
    # nu = 1/4: c_R = sqrt(2 - 2/sqrt(3)) c_s, c_s = sqrt(E / (2 (1 + nu)) / rho)
    cr = math.sqrt(2 - 2 / math.sqrt(3)) * math.sqrt(E / 2.5 / RHO)
    assert table(wd)[-1]["cr"] == pytest.approx(cr, rel=1e-9)


def test_ranks_agree(run, plugin):
    outs = []
    for n in (1, 2, 4):
        _, wd = run(prescribed(plugin, 0.4, 15), nprocs=n)
        outs.append((wd / "tip.txt").read_text().splitlines()[2:])
    assert outs[0] == outs[1] == outs[2]


BAD = [("thickness w", "thickness must be x, y, z or none"), ("through 0", "through must be in (0,1]"),
       ("through 1.5", "through must be in (0,1]"), ("resample -1", "resample must be positive"),
       ("branch 0", "branch must be positive"), ("jump 0", "jump must be positive"),
       ("rayleigh -3", "rayleigh must be a positive speed"), ("jump x", "jump: expects a number")]


@pytest.mark.parametrize("args,msg", BAD, ids=[m for _, m in BAD])
def test_bad_input(fails, plugin, args, msg):
    err = fails(block(8, 6, 3, dx=DX, plugin=plugin) + f"compute t all crack/tip seed 1 1 1 {args}\nrun 0\n")
    assert msg in err


@pytest.mark.parametrize("nprocs", [1, 2])
def test_per_atom_membership_flags_the_crack(run, plugin, nprocs):
    s = prescribed(plugin, 0.4, 10)
    s += ("compute nflag all reduce sum c_tip\nthermo_style custom step c_tip[7] c_nflag\n"
          "dump m all custom 10 members.txt id x y z c_tip\ndump_modify m sort id\nrun 0\n")
    log, wd = run(s, nprocs=nprocs)
    row = re.findall(r"^\s+\d+\s+(\S+)\s+(\S+)\s*$", log, re.M)[-1]
    assert float(row[0]) > 20 and float(row[0]) == float(row[1])
    last = (wd / "members.txt").read_text().split("ITEM: TIMESTEP")[-1].splitlines()[9:]
    m = np.array([list(map(float, l.split())) for l in last])
    flagged = m[m[:, 4] == 1]
    # the members are the particles next to the cut line y = YC (one row each side, damage > 0.3)
    assert np.all(np.abs(flagged[:, 2] / DX - YC) < 1.0)


def test_crack_starting_in_the_surface_layers_is_captured(run, plugin):
    """A crack that starts in the bottom layer of a 9-layer slab next to the seed (as the
    Kalthoff-Winkler notch cracks start at a corner of the notch bottom) and runs through the
    thickness only 2.5 spacings on: with `thickness z` the seed at mid-thickness captures it
    in-plane (its first cracked particles are 4 spacings below the seed, farther than the
    2-spacing capture in 3-D) and the path follows the through-cut; without `thickness` the
    capture stays 3-D and finds nothing."""
    nz, zmid = 9, 4
    s = block(40, NY, nz, dx=DX, plugin=plugin) + f"timestep {DT}\nfix 1 all nve\n"
    s += f"fix c0 all peri/precut segment 0.5 {YC} 2.25 {YC} -1 1.25 units lattice\nrun 0\n"
    x, adv, samples = 2.25, 0.4, 20
    common = f"seed 0.5 {YC} {zmid} capture 2 damage total direction 1 0 0 units lattice"
    s += f"compute tip all crack/tip {common} thickness z\ncompute tip3 all crack/tip {common}\n"
    s += f"fix out all ave/time {NSTEP} 1 {NSTEP} c_tip[*] file tip.txt format \" %.17g\"\n"
    s += f"fix out3 all ave/time {NSTEP} 1 {NSTEP} c_tip3[*] file tip3.txt format \" %.17g\"\n"
    for k in range(samples):
        s += f"fix c{k + 1} all peri/precut segment {x} {YC} {x + adv} {YC} -1 {nz} units lattice\n"
        s += f"run {NSTEP}\n"
        x += adv
    _, wd = run(s)
    last = table(wd)[-1]
    assert last["n"] > 0 and last["tipx"] == pytest.approx(x * DX, abs=3.5 * DX)
    # the path follows the through-cut from its start to its end
    assert last["arc"] == pytest.approx((x - 2.25) * DX, abs=3 * DX)
    assert last["njump"] == 0
    (wd / "tip.txt").write_text((wd / "tip3.txt").read_text())
    assert table(wd)[-1]["n"] == 0
