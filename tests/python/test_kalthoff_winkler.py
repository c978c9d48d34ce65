"""Kalthoff-Winkler deck and driver: point count, notch and impactor geometry, micro-crack
populations, a coarse end-to-end run, the driver's resume / no-overwrite / failure rules, tables."""
import contextlib
import csv
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from pericrack import cli as drv
from pericrack.run import worker as kw_worker   # owns PLUGIN

from conftest import PERICRACK

KW = ROOT / "examples" / "kalthoff-winkler"


def deck(plugin, outdir, dx, **var):
    """A LAMMPS instance with the deck read (norun: nothing integrated yet)."""
    import lammps
    v = {"dx": dx, "out": str(outdir), "kwdir": str(KW), "plugin": plugin, "norun": 1, **var}
    args = ["-log", "none", "-screen", "none", "-nocite"]
    for k, val in v.items():
        args += ["-var", k, str(val)]
    lmp = lammps.lammps(cmdargs=args)
    lmp.file(str(KW / "kw.in"))
    return lmp


def x0_of(lmp):
    return np.ctypeslib.as_array(lmp.gather_atoms("x0", 1, 3)).reshape(-1, 3).copy()


@pytest.fixture(scope="module")
def plate_1mm(tmp_path_factory):
    plugin = str(pathlib.Path(os.environ.get("PERICRACK_PLUGIN", ROOT / "build" / "pericrackplugin.so")))
    lmp = deck(plugin, tmp_path_factory.mktemp("kw1"), 0.001)
    x0 = x0_of(lmp)
    info = {k: lmp.extract_variable(k) for k in ("natoms", "xnotch", "ytip", "zmid", "ne", "dtpd", "nsteps",
                                                 "c_pmb", "delta", "s0_steel")}
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    info["imp"] = [lmp.extract_fix("imp", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k) for k in range(6)]
    lmp.close()
    return x0, info


def test_paper_point_count_and_run_parameters(plate_1mm):
    x0, info = plate_1mm
    assert len(x0) == 180873 == int(info["natoms"])          # 201*101*9 - 2 notches * 2*51*9
    assert int(info["ne"]) == 50 and int(info["nsteps"]) == 1350
    assert info["dtpd"] == pytest.approx(8.7e-8, rel=1e-12)
    assert info["delta"] == pytest.approx(3.015e-3, rel=1e-12)
    assert info["c_pmb"] == pytest.approx(12 * 191e9 / (math.pi * 3.015e-3 ** 4), rel=1e-12)
    assert info["c_pmb"] == pytest.approx(8.83e21, rel=2e-3)   # the value in the host notes
    assert info["s0_steel"] == pytest.approx(0.01, rel=1e-12)


def test_notches_are_two_slots_from_the_impacted_edge(plate_1mm):
    x0, info = plate_1mm
    mm = np.rint(x0 * 1e3).astype(int)
    pts = set(map(tuple, mm))
    for xs in (25, 26, -25, -26):
        assert all((xs, y, 4) not in pts for y in range(50, 101))      # slot removed, 51 rows
        assert (xs, 49, 4) in pts                                     # material below the tip
    for xs in (24, 27, -24, -27):
        assert all((xs, y, 4) in pts for y in range(0, 101))          # beside the slot: intact
    mirrored = set((-x, y, z) for x, y, z in pts)
    assert mirrored == pts                                            # mirror-symmetric plate
    assert mm[:, 0].min() == -100 and mm[:, 0].max() == 100
    assert mm[:, 1].min() == 0 and mm[:, 1].max() == 100 and mm[:, 2].max() == 8
    assert info["xnotch"] == pytest.approx(0.0255) and info["ytip"] == pytest.approx(0.0495)


def test_impactor_just_off_the_edge_between_the_notches(plate_1mm):
    x0, info = plate_1mm
    cx, cy, cz, vx, vy, vz = info["imp"]
    assert (cx, vx, vy, vz) == (0.0, 0.0, -32.0, 0.0)
    assert cz == pytest.approx(0.004)
    face = cy - 0.05                       # axis along y, length 100 mm: the flat face hits the edge
    assert 0 < face - x0[:, 1].max() < 0.1e-3


@pytest.mark.parametrize("dx", [0.004, 0.003, 0.0015])
def test_impactor_touches_exactly_the_edge_between_the_notches(plugin, tmp_path, dx):
    """Also where dx does not divide 100 mm (top row at 99 mm for 3 mm, 100.5 mm for 1.5 mm):
    the face starts just off the plate's real top row, neither inside it nor 1 mm away."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    lmp = deck(plugin, tmp_path, dx)
    x0 = x0_of(lmp)
    face = lmp.extract_fix("imp", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 1) - 0.05
    assert 0 < face - x0[:, 1].max() <= 0.0101 * dx
    lmp.command("run 6 post no")           # 0.04 mm gap closes after 4 steps at 32 m/s
    n = lmp.extract_fix("imp", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 9)
    lmp.close()
    top = np.isclose(x0[:, 1], x0[:, 1].max())
    zmid = 0.5 * x0[:, 2].max()
    inside = top & ((x0[:, 0] ** 2 + (x0[:, 2] - zmid) ** 2) < 0.025 ** 2)
    assert inside.sum() > 0 and n == inside.sum()
    assert np.all(np.abs(x0[inside, 0]) < 0.025)          # never outside the notches


# ------------------------------------------------------------------ bonds across the notch slots --
def lattice_pairs_across(x0, dx, delta, xn, ytip, periodic_z=False):
    """Brute force over the lattice: for every particle, the number of partners within the horizon
    (PERI's bond family: every particle within delta), the number whose bond crosses the slot's
    mid-plane x = +-xn at or above the slot's bottom y = ytip (ends on either side of the plane),
    and the number of those with both ends above ytip (the bonds straight across the slot).
    periodic_z: the layers wrap around (a partner through the periodic boundary is an image)."""
    ijk = np.rint(x0 / dx).astype(int)
    lo = ijk.min(axis=0)
    ijk -= lo
    grid = -np.ones(ijk.max(axis=0) + 1, dtype=int)
    grid[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = np.arange(len(x0))
    r = int(math.floor(delta / dx))
    offsets = [(a, b, c) for a in range(-r, r + 1) for b in range(-r, r + 1) for c in range(-r, r + 1)
               if 0 < (a * a + b * b + c * c) * dx * dx <= delta * delta]
    n_all = np.zeros(len(x0), int)
    n_cross = np.zeros(len(x0), int)
    n_straight = np.zeros(len(x0), int)
    for o in offsets:
        q = ijk + np.array(o)
        if periodic_z:
            q[:, 2] %= grid.shape[2]
        ok = np.all((q >= 0) & (q < grid.shape), axis=1)
        j = np.full(len(x0), -1)
        j[ok] = grid[q[ok, 0], q[ok, 1], q[ok, 2]]
        i = np.nonzero(j >= 0)[0]
        j = j[i]
        n_all[i] += 1
        xi, yi = x0[i, 0], x0[i, 1]
        xj, yj = xi + o[0] * dx, yi + o[1] * dx        # the partner (or its image) seen from i
        for plane in (xn, -xn):
            across = (xi - plane) * (xj - plane) < 0
            yc = yi + (plane - xi) / np.where(across, xj - xi, 1.0) * (yj - yi)
            hit = across & (yc >= ytip - 1e-9 * dx)
            n_cross[i[hit]] += 1
            n_straight[i[hit & (yi > ytip) & (yj > ytip)]] += 1
    return n_all, n_cross, n_straight


@contextlib.contextmanager
def _notch_deck(plugin, tmp_path, dx, **var):
    """The deck set up (bonds built and cut) with a stock damage/atom of our own, not yet invoked;
    closed however the test ends (a LAMMPS instance left open keeps the plugin from the next)."""
    lmp = deck(plugin, tmp_path, dx, **var)
    try:
        lmp.command("compute dmgx all damage/atom")
        lmp.command("run 0 post no")
        yield lmp
    finally:
        lmp.close()


def _intact_across_volume(lmp, x0, xn, ytip, dx):
    """Stock compute damage/atom reads the bond families: with the volume of every particle
    beside a slot on its far side, above the slot's bottom, kept at dx^3 and every other one made
    1e-12 dx^3, 1 - damage of a particle beside the slot on the near side is (volume of its intact
    partners on the far side, above the bottom) / vinter, up to 1e-10. Returns it per particle
    and the mask of those near-side particles (within one horizon of the plane, above the bottom)."""
    far = (((x0[:, 0] > xn) | ((x0[:, 0] < -xn))) & (x0[:, 1] > ytip))
    ids = np.nonzero(~far)[0] + 1
    lmp.command("group farside id " + " ".join(map(str, np.nonzero(far)[0] + 1)))
    lmp.command("group others subtract all farside")
    lmp.command(f"set group others volume {1e-12 * dx ** 3!r}")
    d = np.ctypeslib.as_array(lmp.gather("c_dmgx", 1, 1)).copy()
    near = (~far) & (x0[:, 1] > ytip) & (np.abs(np.abs(x0[:, 0]) - xn) < 3.015 * dx) & (np.abs(x0[:, 0]) < xn)
    assert len(ids) + far.sum() == len(x0)
    return 1.0 - d, near


@pytest.mark.parametrize("dx", [0.004, 0.002])
def test_notch_cut_leaves_no_bond_across_a_slot(plugin, tmp_path, dx):
    """Default deck (notch cut): no bond joins the two sides of a notch slot (issue 12); the cut
    bonds are not damage (damage/atom, the dumps' run damage and crack/tip all start at zero)."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    with _notch_deck(plugin, tmp_path, dx) as lmp:
        x0 = x0_of(lmp)
        xn, ytip, delta = (lmp.extract_variable(k) for k in ("xnotch", "ytip", "delta"))
        n_all, n_cross, n_straight = lattice_pairs_across(x0, dx, delta, xn, ytip)
        assert n_straight.sum() > 0 and n_cross.sum() > n_straight.sum()   # corner bonds under the slot too
        assert lmp.has_id("fix", "notch")
        # every bond across a slot is cut: per particle, the cut partners' share (fix notch, per-atom
        # column 1 = cut partner volume / all partner volume) is the brute-force share of crossing pairs
        cut_share = np.ctypeslib.as_array(lmp.gather("f_notch", 1, 2)).reshape(-1, 2)[:, 0]
        assert np.allclose(cut_share * n_all, n_cross, atol=1e-9)
        assert lmp.extract_fix("notch", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0) == n_cross.sum() / 2
        # none is damage at the start, for LAMMPS' damage/atom (the dumps' run-damage column) and
        # for the crack trackers
        assert np.all(np.ctypeslib.as_array(lmp.gather("c_dmg", 1, 1)) == 0.0)
        for s in "LR":
            tip = lmp.extract_compute(f"tip{s}", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
            assert tip[6] == 0 and tip[3] == 0.0
        # and LAMMPS' own bond families (read by stock damage/atom) hold no bond straight across
        across, near = _intact_across_volume(lmp, x0, xn, ytip, dx)
    assert near.sum() > 0 and np.all(across[near] < 1e-9)


def test_periodic_faces_full_families_and_no_bond_across_a_slot(plugin, tmp_path):
    """`faces periodic` (the face-layer sensitivity row): the thickness wraps around, so a face
    layer's point has as many partners as a mid-plane one, and the notch cut still leaves no bond
    across a slot, through the periodic boundary too (the cut segments reach one horizon beyond
    the faces; with segments ending at the faces those bonds stayed). 2 mm with delta = 2.4 dx:
    the 10 mm thickness exceeds two horizons, as PERI needs for a periodic direction."""
    var = dict(faces="periodic", horizon_ratio=2.4)
    with _notch_deck(plugin, tmp_path, 0.002, **var) as lmp:
        x0 = x0_of(lmp)
        xn, ytip, delta = (lmp.extract_variable(k) for k in ("xnotch", "ytip", "delta"))
        n_all, n_cross, _ = lattice_pairs_across(x0, 0.002, delta, xn, ytip, periodic_z=True)
        n_free, n_cross_free, _ = lattice_pairs_across(x0, 0.002, delta, xn, ytip)
        cut_share = np.ctypeslib.as_array(lmp.gather("f_notch", 1, 2)).reshape(-1, 2)[:, 0]
        wraps = n_cross > n_cross_free
        assert wraps.sum() > 0                   # bonds that cross a slot through the boundary
        assert np.allclose(cut_share * n_all, n_cross, atol=1e-9)
    interior = (np.abs(x0[:, 0]) < 0.015) & (x0[:, 1] > 0.01) & (x0[:, 1] < 0.09)
    face = interior & (x0[:, 2] == x0[:, 2].min())
    assert face.sum() > 0 and np.all(n_all[interior] == n_all[interior].max())
    assert np.all(n_free[face] < n_all[face])    # with free faces the face layer has fewer


def deck_stops(plugin, tmp_path, **var):
    """The deck run by the lmp executable at 4 mm (set-up only): its exit status must be non-zero;
    returns its screen output."""
    v = {"dx": 0.004, "out": str(tmp_path), "kwdir": str(KW), "plugin": plugin, "norun": 1, **var}
    cmd = ["lmp", "-in", str(KW / "kw.in"), "-log", "none", "-nocite"]
    for k, val in v.items():
        cmd += ["-var", k, str(val)]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert proc.returncode != 0
    return proc.stdout


def test_periodic_faces_too_coarse_stops_with_a_message(plugin, tmp_path):
    out = deck_stops(plugin, tmp_path, faces="periodic")
    assert "faces periodic needs the thickness 0.008 m above two horizons 0.02412 m" in out
    assert "faces must be free or periodic, not sides" in deck_stops(plugin, tmp_path, faces="sides")


def test_the_tip_is_captured_beside_a_slot_wider_than_three_spacings(plugin, tmp_path):
    """The first intact column beside the slot lies half the slot plus one spacing from the seed
    (mid-slot, on the slot's bottom face) and half a spacing below it: beyond 2.5 dx once the slot
    spans more than three spacings (the 1.5 mm slot at 0.4 mm; here a 10 mm slot at 2 mm). The
    crack that starts there must still be the tracked tip, not a crack of length 0."""
    lmp = deck(plugin, tmp_path, 0.002, notchw=0.010, nsample=16, pair="peri/pmb/fast")
    first = math.hypot(lmp.extract_variable("colB") + 0.002 - lmp.extract_variable("xnotch"), 0.001)
    assert first > 2.5 * 0.002
    lmp.command("run ${nsteps}")
    rows = np.loadtxt(tmp_path / "tips.txt", comments="#", ndmin=2)
    assert rows[-1, 14] > 0.03          # c_tipR[4]: the right crack's length at 65.25 us
    lmp.close()


def test_model_and_nu_bad_choices_stop_with_a_message(plugin, tmp_path):
    assert "model must be pmb or lps, not xyz" in deck_stops(plugin, tmp_path, model="xyz")
    assert "model lps needs pair peri/lps, peri/lps/fast or peri/lps/omp, not peri/pmb/fast" in \
        deck_stops(plugin, tmp_path, model="lps", pair="peri/pmb/fast")
    assert "nu 0.3 needs model lps" in deck_stops(plugin, tmp_path, nu=0.3)


def test_tracker_bad_choice_stops_and_notch_records_the_root(plugin, tmp_path):
    """tracker notch seeds each crack/tip along its whole slot; root.txt records the height of
    each crack's root above its notch tip, which must lie on the slot (0 to 50 mm)."""
    assert "tracker must be tip or notch, not flank" in deck_stops(plugin, tmp_path, tracker="flank")
    lmp = deck(plugin, tmp_path, 0.004, tracker="notch", nsample=20, pair="peri/pmb/fast")
    lmp.command("run ${nsteps}")
    lmp.close()
    rows = np.loadtxt(tmp_path / "root.txt", comments="#", ndmin=2)
    tips = np.loadtxt(tmp_path / "tips.txt", comments="#", ndmin=2)
    assert rows.shape[0] == tips.shape[0] and rows.shape[1] == 4
    started = tips[:, 14] > 0                  # c_tipR[4]: the right crack's length
    assert started.any()
    assert np.all((rows[:, 2:] >= 0) & (rows[:, 2:] <= 0.05 + 1e-9))


def test_model_lps_keeps_the_fracture_energy_and_runs(plugin, tmp_path):
    """At Poisson's ratio 1/4 the state-based steel has PMB's bulk modulus and the same fracture
    energy per critical stretch (3G = 9K/5 there), so its critical stretch is PMB's; at 0.3 the
    LPS relation gives a smaller one. A few samples at 4 mm run with finite tips."""
    pmb = deck(plugin, tmp_path / "pmb", 0.004)
    s0_pmb, g0_pmb = pmb.extract_variable("s0_steel"), pmb.extract_variable("G0_model")
    pmb.close()
    for nu, rel in ((0.25, 0.0), (0.3, -0.026)):
        lps = deck(plugin, tmp_path / f"lps{nu}", 0.004, model="lps", nu=nu)
        assert lps.extract_variable("G0_model") == pytest.approx(g0_pmb, rel=1e-12)
        assert lps.extract_variable("s0_steel") / s0_pmb - 1 == pytest.approx(rel, abs=1.5e-3)
        lps.close()
    lmp = deck(plugin, tmp_path / "run", 0.004, model="lps", nsample=3)
    lmp.command("run ${nsteps}")
    rows = np.loadtxt(tmp_path / "run" / "tips.txt", comments="#", ndmin=2)
    assert len(rows) == 4 and np.all(np.isfinite(rows))
    lmp.close()


@pytest.mark.parametrize("dx", [0.004, 0.002])
def test_notch_bridged_keeps_the_bonds_across_a_slot(plugin, tmp_path, dx):
    """`notch bridged` (the deck before issue 12: particles deleted only): every lattice pair
    across the slot within the horizon is an intact bond."""
    with _notch_deck(plugin, tmp_path, dx, notch="bridged") as lmp:
        x0 = x0_of(lmp)
        xn, ytip, delta = (lmp.extract_variable(k) for k in ("xnotch", "ytip", "delta"))
        n_all, n_cross, n_straight = lattice_pairs_across(x0, dx, delta, xn, ytip)
        assert not lmp.has_id("fix", "notch") and lmp.has_id("fix", "imp")     # no notch fix
        across, near = _intact_across_volume(lmp, x0, xn, ytip, dx)
    # vinter = all partners (nothing cut): 1 - damage = intact far-side partners / all partners
    assert n_straight[near].sum() > 0
    assert np.allclose(across[near] * n_all[near], n_straight[near], atol=1e-6)


def test_notch_cut_with_micro_cracks_run_damage_starts_at_zero(plugin, tmp_path):
    """Two precut fixes (notch: damage ignore, mc: damage count): the run-damage quantities the
    deck reads -- the dump column f_mc[2] and compute crack/tip's run damage (damage joined) --
    are zero at the start, and damage/atom shows the micro-cracks but not the notch cut."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    with _notch_deck(plugin, tmp_path, 0.002, mc="random", seed=2) as lmp:
        x0 = x0_of(lmp)
        run = np.ctypeslib.as_array(lmp.gather("f_mc", 1, 2)).reshape(-1, 2)[:, 1].copy()
        dmg = np.ctypeslib.as_array(lmp.gather("c_dmg", 1, 1)).copy()
        xn, ytip = lmp.extract_variable("xnotch"), lmp.extract_variable("ytip")
        assert lmp.has_id("fix", "notch")
        ncut = [lmp.extract_fix(f, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0) for f in ("notch", "mc")]
        tips = [[v for v in lmp.extract_compute(f"tip{s}", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)[:9]] for s in "LR"]
    assert ncut[0] > 0 and ncut[1] > 0
    assert np.all(run == 0.0)
    assert all(t[6] == 0 and t[3] == 0.0 for t in tips)
    assert dmg.max() > 0.2                                   # the micro-cracks' faces
    # the slot faces, far from every micro-crack (zones end 15 mm from the tip; 1 mm off the slot
    # at least): particles beside the slot more than 20 mm above its bottom carry no damage
    beside = (np.abs(np.abs(x0[:, 0]) - xn) < 0.01) & (x0[:, 1] > ytip + 0.02)
    assert beside.sum() > 0 and np.all(dmg[beside] == 0.0)


def _population(plugin, tmp_path, name, **var):
    out = tmp_path / name
    out.mkdir()
    lmp = deck(plugin, out, 0.004, mc="random", **var)
    lmp.command("run 0 post no")
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    ncut = lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0)
    tip = (lmp.extract_variable("xnotch"), lmp.extract_variable("ytip"))
    lmp.close()
    segs = [list(map(float, l.split()[1:])) for l in (out / "microcracks.txt").read_text().splitlines()
            if l.startswith("segment")]
    return np.array(segs), ncut, tip


def test_micro_crack_population_reproducible_from_seed(plugin, tmp_path):
    a, ncut_a, tip = _population(plugin, tmp_path, "a", seed=3)
    b, ncut_b, _ = _population(plugin, tmp_path, "b", seed=3)
    c, _, _ = _population(plugin, tmp_path, "c", seed=4)
    assert a.shape == (32, 6) and np.array_equal(a, b) and ncut_a == ncut_b > 0
    assert c.shape == a.shape and not np.array_equal(a, c)
    # every crack: 5 mm long, centre within 15 mm (A0) of one notch tip, outside the notch slot
    length = np.hypot(a[:, 2] - a[:, 0], a[:, 3] - a[:, 1])
    assert np.allclose(length, 0.005)
    cx, cy = 0.5 * (a[:, 0] + a[:, 2]), 0.5 * (a[:, 1] + a[:, 3])
    r = np.minimum(np.hypot(cx - tip[0], cy - tip[1]), np.hypot(cx + tip[0], cy - tip[1]))
    assert np.all(r <= 0.015)
    assert np.sum(cx > 0) == 16 and np.sum(cx < 0) == 16


@pytest.mark.parametrize("area,mult,per_tip", [("A1", 1.0, 7), ("A2", 1.0, 28), ("A0", 1.25, 20),
                                               ("A0", 0.75, 12)])
def test_micro_crack_counts_follow_area_and_density(plugin, tmp_path, area, mult, per_tip):
    segs, _, _ = _population(plugin, tmp_path, "p", seed=1, area=area, mult=mult)
    assert len(segs) == 2 * per_tip


@pytest.mark.parametrize("orient,right,left", [("aligned", 160.0, 20.0), ("perpendicular", 70.0, 110.0)])
def test_micro_crack_study_factors(plugin, tmp_path, orient, right, left):
    """The study's factors (issue 14): length, zone radius, least distance, orientation along or
    across the reference crack path (-20 deg from +x at the right tip, mirrored at the left)."""
    segs, _, tip = _population(plugin, tmp_path, "f", seed=2, mclen=0.003, zscale=2, mcgap=0.0025,
                               mcorient=orient)
    length = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    assert np.allclose(length, 0.003)
    ang = np.degrees(np.arctan2(segs[:, 3] - segs[:, 1], segs[:, 2] - segs[:, 0])) % 180.0
    cx, cy = 0.5 * (segs[:, 0] + segs[:, 2]), 0.5 * (segs[:, 1] + segs[:, 3])
    assert np.allclose(ang[cx > 0], right) and np.allclose(ang[cx < 0], left)
    # zones of 30 mm about each tip, each kept to its own half of the plate
    r = np.minimum(np.hypot(cx - tip[0], cy - tip[1]), np.hypot(cx + tip[0], cy - tip[1]))
    assert np.all(r <= 0.030) and r.max() > 0.02
    right_zone = np.hypot(cx - tip[0], cy - tip[1]) <= 0.030
    assert np.all((cx > 0) == right_zone)
    # no two cracks closer than 2.5 mm (segment to segment, sampled along each)
    pts = [np.linspace(s[:2], s[2:4], 31) for s in segs]
    dmin = min(np.min(np.linalg.norm(pts[i][:, None] - pts[j][None], axis=2))
               for i in range(len(pts)) for j in range(i + 1, len(pts)))
    assert dmin >= 0.0025 - 1e-9


def test_micro_crack_bad_orientation_stops_with_a_message(plugin, tmp_path):
    out = deck_stops(plugin, tmp_path, mc="random", mcorient="sideways")
    assert "unknown mcorient sideways: random, aligned or perpendicular" in out


def test_crescent_include_matches_its_generator():
    assert (KW / "crescents" / "arcs.in").read_text() == drv.crescent_include()
    assert len(drv.crescent_segments()) == 13


def test_paper_values_in_project_reference():
    paper = drv.load_paper()
    assert paper["reference"]["avg_velocity_mps"] == "1345"
    assert paper["reference"]["initiation_us"] == "30.5"
    assert [paper[f"density_{m}"]["avg_velocity_mps"] for m in ("0.75", "1.00", "1.25")] == ["1327", "1284", "1165"]
    assert paper["area_A2"]["edge_us"] == "104.4"


def test_case_names():
    assert drv.canonical("area_A0_s2") == "density_1.00_s2"
    assert drv.case_spec("area_A2_s3")["area"] == "A2"
    with pytest.raises(ValueError):
        drv.case_spec("density_x")
    allc = drv.sweep_cases("all", seeds=5)
    assert len(allc) == 2 + 15 + 10 and len(set(map(drv.canonical, allc))) == len(allc)


# ------------------------------------------------------------------- the driver end to end --
@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    """Reference and one random case at 4 mm, full 117 us (a few seconds each)."""
    res = tmp_path_factory.mktemp("kwres")
    log = []
    states = drv.run_cases(["reference", "density_1.00_s1"], dx=0.004, results=res, np_=1, jobs=2,
                           echo=log.append, poll=0.2)
    return res, states, log


def test_driver_runs_and_reports(coarse):
    res, states, log = coarse
    assert states == {"reference": "ran", "density_1.00_s1": "ran"}
    r = json.loads((res / "reference" / "result.json").read_text())
    assert r["status"] == "ok" and r["natoms"] == 2600 and len(r["series"]["time"]) == 28
    assert r["series"]["time"][21] == pytest.approx(91.35e-6, rel=1e-9)
    assert (res / "reference" / "damage_91.4us.npz").exists() and (res / "reference" / "tips.txt").exists()
    assert any("(27/27)" in l for l in log)                       # progress was shown
    m = r["metrics"]
    assert m["L"]["initiation_us"] is not None and m["R"]["initiation_us"] is not None
    # mirror symmetry of the two cracks (the deck is symmetric; a rank-free serial run)
    s = r["series"]
    assert np.allclose(s["L_length"], s["R_length"], atol=1e-9)
    # the damage field at 91.4 us is mirror-symmetric about x = 0 (tips themselves are not compared:
    # compute crack/tip breaks ties by the smallest x, which is not mirror-invariant)
    d = np.load(res / "reference" / "damage_91.4us.npz")
    key = {tuple(np.rint(p * 1e4).astype(int)): v for p, v in zip(d["x0"], d["damage"])}
    diff = [abs(v - key[(-k[0], k[1], k[2])]) for k, v in key.items()]
    assert max(d["damage"]) > 0.3 and np.mean(np.array(diff) > 0.05) < 0.02
    assert np.array_equal(d["run_damage"], d["damage"])          # no micro-cracks: the same field
    # with micro-cracks the run damage is precut's column 2 (it came back as zeros before issue 12):
    # the running cracks show, the micro-cracks' own cut faces do not, never above the total
    dm = np.load(res / "density_1.00_s1" / "damage_91.4us.npz")
    assert dm["run_damage"].max() > 0.3 and np.all(dm["run_damage"] <= dm["damage"] + 1e-12)
    assert np.any((dm["damage"] > 0.3) & (dm["run_damage"] == 0.0))
    assert r["notch"]["notch"] == "cut" and r["notch"]["bonds_cut"] > 0
    assert r["horizon"] == pytest.approx(3.015 * 0.004) and r["plate_x"] == pytest.approx([-0.1, 0.1])
    for side in "LR":
        assert m[side]["pd_initiation_us"] is not None and m[side]["pd_angle_deg"] is not None
    # the tips as CSV, readable by pericrack.analysis.metrics with the deck's compute IDs
    proc = subprocess.run([*PERICRACK, "metrics",
                           str(res / "reference" / "tips.csv"), "--tip", "tipR", "--horizon", repr(r["horizon"]),
                           "--side", "-0.1", "0.1", "--json"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    cli = json.loads(proc.stdout)
    assert cli["paper"]["initiation_time"] * 1e6 == pytest.approx(m["R"]["pd_initiation_us"])
    assert cli["paper"]["angle_deg"] == pytest.approx(m["R"]["pd_angle_deg"], abs=0.05)
    # the impactor's velocity against the plate's momentum from its particles' velocities and
    # masses: what the plate gained the impactor (the deck's 1.57 kg at -32 m/s) lost, every sample
    mass, p0 = 1.57, 1.57 * -32.0
    assert s["imp_vy"][0] == -32.0 and s["body_py"][0] == 0.0
    for vy, pb in zip(s["imp_vy"], s["body_py"]):
        assert mass * vy == pytest.approx(p0 - pb, rel=0, abs=1e-10 * abs(p0))
    assert m["L"]["impactor_vy_end"] == s["imp_vy"][-1]
    assert s["body_py"][-1] < 0.05 * p0            # a real share went into the plate
    assert all(b >= a - 1e-12 for a, b in zip(s["imp_vy"], s["imp_vy"][1:]))     # it only slows
    csv_p, md_p = drv.write_tables("t", ["reference", "density_1.00_s1"], res)
    rows = list(csv.DictReader(open(csv_p)))
    ref = [x for x in rows if x["case"] == "reference" and x["crack"] == "both"][0]
    assert ref["paper_avg_speed"] == "1345" and ref["paper_initiation_us"] == "30.5"
    assert float(ref["initiation_us"]) == pytest.approx(m["L"]["initiation_us"])
    md = md_p.read_text()
    assert "(1345)" in md and "(1284)" in md
    figs = drv.make_figures("t", ["reference", "density_1.00_s1"], res)
    assert all(f.stat().st_size > 1000 for f in figs)
    assert [f.name for f in figs] == ["t_damage_91.4us.png", "t_speed.png", "t_tips.png", "t_impactor.png",
                                      "t_path_speed.png", "t_microcracks.png"]
    # the crack-path table (issue 13) from the cases' path.txt
    assert "Crack path (compute crack/tip values 10-17" in md and "| reference | 1 (2, 2) |" in md


def test_paper_figures_show_what_the_runs_hold(coarse, tmp_path):
    """The report's figures (pericrack.output.figures) from the coarse runs: the numbers they mark are
    the runs' own, the notch slots drawn where the deck has no particle, every micro-crack drawn."""
    from pericrack.output import figures as kw_figures
    res, _, _ = coarse
    figs = drv.make_figures("f", ["reference", "density_1.00_s1"], res, tmp_path)
    assert (tmp_path / "f_speed.png").exists() and (tmp_path / "f_microcracks.png").exists()
    marked = json.loads((tmp_path / "f_speed.json").read_text())
    (panel, cases), = marked.items()
    assert panel.startswith("density series") and list(cases) == ["reference", "n0"]
    # the reference's two cracks are mirror images: the median is theirs, and its largest value in
    # the window is the largest local continuous speed pericrack.analysis.speed finds in it (the table's)
    ref = drv.load_results(["reference"], res)["reference"]["path_metrics"]
    assert cases["reference"]["cracks"] == 2
    assert cases["reference"]["max"][1] == pytest.approx(ref["R"]["max_speed_window"], rel=1e-9)
    assert cases["reference"]["max"][0] == pytest.approx(ref["R"]["max_speed_window_time"], rel=1e-9)
    t_ini = cases["reference"]["initial"][0]
    assert drv.WINDOW[0] <= t_ini <= cases["reference"]["max"][0] <= drv.WINDOW[1]
    # the slots: no particle inside, the columns beside them present
    d = np.load(res / "reference" / "damage_91.4us.npz")
    x0 = d["x0"]
    r = json.loads((res / "reference" / "result.json").read_text())
    slots = kw_figures.notch_slots(0.004, {k: tuple(v) for k, v in r["seeds"].items()})
    assert len(slots) == 2
    for xa, ya, xb, yb in slots:
        inside = (x0[:, 0] > xa) & (x0[:, 0] < xb) & (x0[:, 1] > ya) & (x0[:, 1] < yb)
        assert not inside.any()
        for xc in (xa - 0.002, xb + 0.002):                  # the material columns either side
            assert np.any(np.isclose(x0[:, 0], xc) & (x0[:, 1] > ya))
    # every micro-crack of the case's file, as many as the fix cut
    rm = json.loads((res / "density_1.00_s1" / "result.json").read_text())
    segs = kw_figures.read_segments(res / "density_1.00_s1" / "microcracks.txt")
    assert len(segs) == rm["microcracks"]["cracks"] == 32
    assert all(abs(math.hypot(x2 - x1, y2 - y1) - 0.005) < 1e-9 for x1, y1, x2, y2 in segs)
    assert len(figs) == 6


def test_driver_resumes_without_rerunning(coarse):
    res, _, _ = coarse
    before = (res / "reference" / "result.json").stat().st_mtime_ns
    states = drv.run_cases(["reference", "area_A0_s1"], dx=0.004, results=res, echo=lambda *_: None)
    assert states == {"reference": "done", "density_1.00_s1": "done"}
    assert (res / "reference" / "result.json").stat().st_mtime_ns == before


def test_driver_never_overwrites_a_finished_result(coarse, tmp_path):
    res, _, _ = coarse
    with pytest.raises(RuntimeError, match="not overwritten"):
        drv.run_cases(["reference"], dx=0.004, results=res, nsample=2, echo=lambda *_: None)
    # --force moves the old result aside, then runs
    import shutil
    copy = tmp_path / "copy"
    shutil.copytree(res, copy)
    states = drv.run_cases(["reference"], dx=0.004, results=copy, nsample=2, force=True, echo=lambda *_: None)
    assert states == {"reference": "ran"}
    old = [p for p in copy.iterdir() if p.name.startswith("reference.old-")]
    assert len(old) == 1 and json.loads((old[0] / "result.json").read_text())["params"]["nsample"] == 27
    assert json.loads((copy / "reference" / "result.json").read_text())["params"]["nsample"] == 2


def test_failed_case_is_reported(tmp_path, monkeypatch):
    monkeypatch.setattr(kw_worker, "PLUGIN", tmp_path / "missing-plugin.so")
    log = []
    states = drv.run_cases(["reference"], dx=0.004, results=tmp_path, nsample=1, echo=log.append, poll=0.2)
    assert states == {"reference": "failed"}
    assert any("FAILED reference" in l for l in log)
    r = json.loads((tmp_path / "reference" / "result.json").read_text())
    assert r["status"] == "failed" and "kw.in: no plugin at " + str(tmp_path / "missing-plugin.so") in r["output_tail"]
    _, md = drv.write_tables("f", ["reference"], tmp_path)
    assert "FAILED: reference" in md.read_text()
    # a failed attempt is not a finished result: the next call retries it (and keeps the old one)
    monkeypatch.setattr(kw_worker, "PLUGIN", pathlib.Path(os.environ.get("PERICRACK_PLUGIN",
                                                                   ROOT / "build" / "pericrackplugin.so")))
    states = drv.run_cases(["reference"], dx=0.004, results=tmp_path, nsample=1, echo=log.append, poll=0.2)
    assert states == {"reference": "ran"}
    assert any(p.name.startswith("reference.old-") for p in tmp_path.iterdir())
