"""fix peri/energy: the energy budget against independent sums over bonds (numpy), energy
conservation, the critical energy release rate, impactor contact, MPI, restart and bad input.

The oracle: every pair of particles whose reference distance is within the horizon is a bond
(that is how PERI builds its families); a bond with stretch s holds 1/2 c s^2 |xi| lambda V_i V_j,
lambda being peri/pmb's partial-volume factor (written here again: 1/2 + (delta - |xi|)/dx within
half a spacing of the horizon, else 1); with alpha = 0 a bond breaks at the first step at which its
stretch exceeds s0. Positions come from dumps of every step, so the oracle sees what the pair saw."""
import itertools
import math

import numpy as np
import pytest

from peri_setup import E, HORIZON_RATIO, RHO, micromodulus
from test_impactor import OBLIQUE, impactor_cmd, thermo_rows
from test_pair_fast import deck, snapshots

DX = 0.002
VOL = DX ** 3
DELTA = HORIZON_RATIO * DX
C = micromodulus(DELTA)
S0 = 0.01
STYLES = ["peri/pmb", "peri/pmb/omp", "peri/pmb/fast"]


def body(plugin, style, nx, ny, nz, **kw):
    s = deck(plugin, style=style, nx=nx, ny=ny, nz=nz, **kw)
    if style.endswith("/omp"):
        s = "package omp 1\n" + s
    return s


# ---- the independent oracle ----------------------------------------------------------------------

def pmb_lambda(r0):
    return np.where(np.abs(r0 - DELTA) <= 0.5 * DX, 0.5 + (DELTA - r0) / DX, 1.0)


def min_image(d, period):
    """Minimum image along the periodic directions (period[k] = box length or None)."""
    d = d.copy()
    for k, p in enumerate(period):
        if p:
            d[..., k] -= p * np.round(d[..., k] / p)
    return d


def all_bonds(x0, period=(None, None, None)):
    """Every pair i < j within the horizon in the reference configuration: (i, j, r0)."""
    d = min_image(x0[:, None, :] - x0[None, :, :], period)
    r = np.sqrt((d * d).sum(-1))
    i, j = np.nonzero(np.triu(r <= DELTA, k=1))
    return i, j, r[i, j]


def stretch(x, i, j, r0, period=(None, None, None)):
    d = min_image(x[i] - x[j], period)
    return (np.sqrt((d * d).sum(-1)) - r0) / r0


def bond_energy(s, r0, c=C):
    return 0.5 * c * s * s * r0 * pmb_lambda(r0) * VOL * VOL


# ---- 1. an elastic wave: energy conserved, strain energy = the bond sum ---------------------------

def standing_wave(plugin, style, frac, steps, nx=30):
    """The fundamental longitudinal mode of a free bar: v_x = v0 cos(pi x / L), no bond breaks."""
    length = nx * DX
    s = body(plugin, style, nx, 4, 4, s0=1.0)
    s += f"""variable vx atom 2.0*cos(PI*(x+{DX / 2})/{length})
velocity all set v_vx 0 0 units box
fix 1 all nve
fix dtc all peri/timestep set {frac}
fix en all peri/energy peratom 100
fix av all ave/time 1 1 1 f_en[1] f_en[2] f_en[6] f_en[8] file budget.txt format " %.17g"
compute pea all pe/atom
dump d all custom {steps} dump.txt id x y z vx f_en[1] f_en[2] c_pea
dump_modify d sort id format float %.17g
thermo_style custom step f_en[1] f_en[2] f_en[3] f_en[6] f_en[8]
thermo_modify format float %.17g
thermo {steps}
run {steps}
"""
    return s


@pytest.mark.parametrize("style", STYLES)
def test_elastic_wave_conserves_energy_and_strain_is_the_bond_sum(run, plugin, style):
    log, wd = run(standing_wave(plugin, style, 0.5, 400))
    budget = np.loadtxt(wd / "budget.txt")              # step, KE, strain, total, residual
    e0 = budget[0, 3]
    first, last = snapshots(wd)[0], snapshots(wd)[-1]  # id x y z vx W D pe/atom
    # the reference: the initial kinetic energy, summed here from the velocities
    assert e0 == pytest.approx(0.5 * RHO * VOL * (first[:, 4] ** 2).sum(), rel=1e-13)
    # not vacuous: the energy went back and forth between kinetic and strain energy
    assert budget[:, 2].max() > 0.99 * e0 and budget[:, 1].min() < 0.01 * e0
    # velocity Verlet at half the stable step: bounded, dt^2 error (measured 5.26e-4)
    drift = np.abs(budget[:, 3] - e0).max() / e0
    assert drift < 1e-3, drift
    np.testing.assert_allclose(budget[:, 4], budget[:, 3] - e0, rtol=0, atol=1e-15 * e0)

    # the strain energy at the last step against the bond sum over all pairs of the reference
    i, j, r0 = all_bonds(first[:, 1:4])
    e = bond_energy(stretch(last[:, 1:4], i, j, r0), r0)
    strain = thermo_rows(log)[-1]["f_en[2]"]
    assert strain > 0.1 * e0
    assert strain == pytest.approx(e.sum(), rel=1e-9)
    # per atom: half of each bond to each end, per unit volume; the pair's own pe/atom agrees
    w = (np.bincount(i, e, len(last)) + np.bincount(j, e, len(last))) / (2 * VOL)
    np.testing.assert_allclose(last[:, 5], w, rtol=1e-9, atol=1e-12 * w.max())
    np.testing.assert_allclose(last[:, 5], last[:, 7], rtol=1e-9, atol=1e-12 * w.max())
    assert (last[:, 6] == 0).all()


def test_energy_error_is_second_order_in_dt(run, plugin):
    drifts = []
    for frac, steps in ((0.5, 400), (0.25, 800)):
        _, wd = run(standing_wave(plugin, "peri/pmb", frac, steps))
        b = np.loadtxt(wd / "budget.txt")
        drifts.append(np.abs(b[:, 3] - b[0, 3]).max() / b[0, 3])
    # measured 5.26e-4 and 1.31e-4: ratio 4.02
    assert 3.0 < drifts[0] / drifts[1] < 5.0, drifts
    assert drifts[1] < 2.5e-4


# ---- 2. breaking: the dissipated energy is the energy of the bonds at the step they broke ---------

SPLIT_N = (20, 7, 7)      # periodic in y and z: 14 mm > 2 delta, no bond sees two images
SPLIT_STEPS = 150
SPLIT_PERIOD = (None, 7 * DX, 7 * DX)


def split_bar(plugin, style, v0=50.0, frac=0.25, steps=SPLIT_STEPS, dump=1, extra="", tail=None):
    """A bar whose halves fly apart at +-v0: it breaks near the middle plane."""
    nx, ny, nz = SPLIT_N
    s = body(plugin, style, nx, ny, nz, s0=S0, boundary="s p p")
    s += f"""region right block {(nx - 1) / 2} INF INF INF INF INF units lattice
group right region right
group left subtract all right
velocity left set -{v0} 0 0 units box
velocity right set {v0} 0 0 units box
fix 1 all nve
fix dtc all peri/timestep set {frac}
{extra}
fix en all peri/energy peratom 1
compute dsum all reduce sum f_en[2]
thermo_style custom step f_en[1] f_en[2] f_en[3] f_en[6] f_en[8] f_en[9] f_en[10] f_en[11] f_en[12] c_dsum
thermo_modify format float %.17g
thermo 1
"""
    if dump:
        s += f"dump d all custom {dump} dump.txt id x y z\ndump_modify d sort id format float %.17g\n"
    s += tail if tail is not None else f"run {steps}\n"
    return s


def oracle_dissipation(snaps, s0=S0, period=SPLIT_PERIOD):
    """Per step: the summed energy of the bonds that broke up to it, their count, and the same
    with every broken bond taken at exactly s0 (the lower bound, for the G check)."""
    i, j, r0 = all_bonds(snaps[0][:, 1:4], period)
    intact = np.ones(len(i), bool)
    diss, count, at_s0 = [0.0], [0], [0.0]
    for snap in snaps[1:]:
        s = stretch(snap[:, 1:4], i, j, r0, period)
        new = intact & (s > s0)
        intact &= ~new
        diss.append(diss[-1] + bond_energy(s[new], r0[new]).sum())
        count.append(count[-1] + int(new.sum()))
        at_s0.append(at_s0[-1] + bond_energy(np.full(new.sum(), s0), r0[new]).sum())
    return np.array(diss), np.array(count), np.array(at_s0)


def lattice_g0(s0=S0, c=C):
    """The discrete G0: per unit area of a lattice plane, every bond that crosses it, each at s0
    (bond xi crosses |xi_x| / dx planes x = const per lattice site; area per site dx^2)."""
    n = int(HORIZON_RATIO) + 1
    g = 0.0
    for a, b, k in itertools.product(range(1, n + 1), range(-n, n + 1), range(-n, n + 1)):
        r = math.sqrt(a * a + b * b + k * k) * DX
        if r <= DELTA:
            g += a * float(bond_energy(np.array(s0), np.array(r), c)) / DX ** 2
    return g


@pytest.mark.parametrize("style", STYLES)
def test_dissipated_energy_is_the_energy_of_the_broken_bonds(run, plugin, style):
    log1, wd1 = run(split_bar(plugin, style))
    log2, wd2 = run(split_bar(plugin, style), nprocs=2)
    rows1, rows2 = thermo_rows(log1), thermo_rows(log2)
    diss, count, _ = oracle_dissipation(snapshots(wd1))
    assert len(rows1) == len(diss) == SPLIT_STEPS + 1
    got = np.array([r["f_en[3]"] for r in rows1])
    nbroken = np.array([r["f_en[9]"] for r in rows1])
    # not vacuous: thousands of bonds broke, over many steps
    assert count[-1] > 3000 and len(np.unique(count)) > 10
    np.testing.assert_array_equal(nbroken, count)
    np.testing.assert_allclose(got, diss, rtol=1e-9, atol=1e-12 * diss[-1])
    # per atom: half of each broken bond to each end; summed with the volumes, the global value
    assert rows1[-1]["c_dsum"] * VOL == pytest.approx(rows1[-1]["f_en[3]"], rel=1e-10)
    # two ranks (the crack runs along their boundary): the same bonds, the same energy
    for key in ("f_en[3]", "f_en[9]", "f_en[1]", "f_en[2]", "f_en[12]", "c_dsum"):
        np.testing.assert_allclose([r[key] for r in rows2], [r[key] for r in rows1], rtol=1e-9,
                                   atol=1e-12 * rows1[0]["f_en[6]"], err_msg=key)
    assert all(r["f_en[11]"] == 0 for r in rows1)     # no partner was lost from sight
    # the balance closes once the breaking-step work (value 12) is in it
    e0 = rows1[0]["f_en[6]"]
    worst = max(abs(r["f_en[8]"]) for r in rows1)
    assert worst < 1e-3 * e0, worst / e0
    assert rows1[-1]["f_en[12]"] > 5 * worst


def test_g0_formulas_and_the_split_bar(run, plugin):
    """G0 = pi c s0^2 delta^5 / 10 = 9 K delta s0^2 / 5 (K = c pi delta^4 / 18; with this
    project's c = 12 E / (pi delta^4), K = 2 E / 3, the bulk modulus at nu = 1/4)."""
    g0 = math.pi * C * S0 ** 2 * DELTA ** 5 / 10
    bulk = E / (3 * (1 - 2 * 0.25))
    assert g0 == pytest.approx(9 * bulk * DELTA * S0 ** 2 / 5, rel=1e-12)
    # independent derivation: the energy of all bonds across a unit area of the plane z = 0 is the
    # integral over bond vectors xi (xi_z > 0) of xi_z * w(xi), w = c s0^2 |xi| / 2: midpoint rule
    n = 160
    h = 2 * DELTA / n
    t = -DELTA + h * (np.arange(n) + 0.5)
    X, Y, Z = np.meshgrid(t, t, t[t > 0], indexing="ij")
    R = np.sqrt(X * X + Y * Y + Z * Z)
    g_quad = (Z * 0.5 * C * S0 ** 2 * R * (R < DELTA)).sum() * h ** 3
    assert g_quad == pytest.approx(g0, rel=5e-3)
    # the lattice with PMB's partial volumes has 0.860 of it (like C11: 0.854)
    g_lat = lattice_g0()
    assert g_lat / g0 == pytest.approx(0.8604, abs=1e-3)

    # a bar split by its halves flying apart: the dissipated energy per unit cross-section
    log, wd = run(split_bar(plugin, "peri/pmb"))
    rows = thermo_rows(log)
    area = SPLIT_N[1] * SPLIT_N[2] * DX * DX
    diss, count, at_s0 = oracle_dissipation(snapshots(wd))
    step = 100          # the two halves are apart; later reflections break a few more bonds
    g_run = rows[step]["f_en[3]"] / area
    plane_bonds = 70 * SPLIT_N[1] * SPLIT_N[2]     # bonds across one lattice plane
    assert count[step] >= plane_bonds
    # the bonds break above s0 (dynamic overshoot of the last step) and a few more than one
    # plane's break: measured G_run = 1.063 G_lattice = 0.915 G0 (dt = 0.25 of the stable step)
    assert at_s0[step] / area >= 0.99 * g_lat
    assert 1.0 < g_run / g_lat < 1.12, g_run / g_lat


@pytest.mark.parametrize("order", ["precut first", "precut last"])
def test_precut_bonds_are_not_dissipation(run, plugin, order):
    """The middle plane pre-cut: the halves fly apart without any bond breaking, whichever fix
    comes first (the cuts are made in the setup, before the bond snapshot)."""
    cut = f"fix cut all peri/precut plane {SPLIT_N[0] / 2 - 0.5} 3 3 1 0 0 0 1 0 100 100\n"
    out = "thermo_style custom step f_en[3] f_en[9] f_cut[1] f_en[6] f_en[8]\nrun 60\n"
    if order == "precut first":
        s = split_bar(plugin, "peri/pmb", dump=0, extra=cut, tail=out)
    else:
        s = split_bar(plugin, "peri/pmb", dump=0, tail=cut + out)
    rows = thermo_rows(run(s)[0])
    assert rows[-1]["f_cut[1]"] >= 70 * SPLIT_N[1] * SPLIT_N[2]
    assert all(r["f_en[3]"] == 0 and r["f_en[9]"] == 0 for r in rows)
    assert max(abs(r["f_en[8]"]) for r in rows) < 1e-6 * rows[0]["f_en[6]"]


def test_every_n_finds_the_same_bonds_later(run, plugin):
    """every 5: the bonds broken in the last 5 steps are found at the next multiple of 5 and taken
    at that step's stretch (larger: the faces keep opening); no breaking-step work."""
    rows = {}
    for every in (1, 5):
        s = split_bar(plugin, "peri/pmb", dump=0, steps=60)
        s = s.replace("peri/energy peratom 1", f"peri/energy every {every} peratom {every}")
        s = s.replace("thermo 1\n", "thermo 5\n")
        log, _ = run(s)
        rows[every] = thermo_rows(log)
    for r1, r5 in zip(rows[1], rows[5]):
        assert r1["Step"] == r5["Step"]
        assert r5["f_en[9]"] == r1["f_en[9]"]
        assert r1["f_en[3]"] <= r5["f_en[3]"] <= 1.5 * r1["f_en[3]"] + 1e-12
    assert rows[1][-1]["f_en[9]"] > 3000
    assert rows[5][-1]["f_en[3]"] > 1.01 * rows[1][-1]["f_en[3]"]   # measured: 1.14
    assert all(r["f_en[12]"] == 0 for r in rows[5])


# ---- 3. impactor: the energy lost by the impactor is the energy gained by the body --------------

def impact(plugin, contact, s0, dt, steps):
    """test_impactor's oblique hit of an 8 x 8 x 8 block, with the energy budget every 1/40 of it."""
    s = body(plugin, "peri/pmb", 8, 8, 8, s0=s0)
    s += f"timestep {dt}\nfix 1 all nve\n" + impactor_cmd(contact, **OBLIQUE)
    s += "fix en all peri/energy impactor imp\n"
    s += ("thermo_style custom step " + " ".join(f"f_en[{k}]" for k in range(1, 13)) +
          f" f_imp[10] f_imp[11] f_imp[15]\nthermo_modify format float %.17g\nthermo {steps // 40}\n"
          f"run {steps}\n")
    return s


IMP_E0 = 0.5 * OBLIQUE["mass"] * sum(v * v for v in OBLIQUE["velocity"])


def test_penalty_contact_balance(run, plugin):
    """Penalty contact with bonds breaking: impactor kinetic energy lost = body energy gained
    (kinetic + strain + dissipated + breaking-step work) + penalty energy, to Verlet's dt^2."""
    worst, step_work = [], []
    for dt, steps in ((5e-8, 1200), (2.5e-8, 2400)):
        s = impact(plugin, "penalty", 0.003, dt, steps)
        rows = thermo_rows(run(s)[0])
        assert rows[0]["f_en[6]"] == pytest.approx(IMP_E0, rel=1e-12)
        for r in rows:
            assert r["f_en[4]"] == r["f_imp[11]"] and r["f_en[5]"] == r["f_imp[15]"]
            lost = IMP_E0 - r["f_en[4]"]
            assert lost == pytest.approx(r["f_en[7]"] + r["f_en[5]"] - r["f_en[8]"], abs=1e-12 * IMP_E0)
        worst.append(max(abs(r["f_en[8]"]) for r in rows) / IMP_E0)
        # not vacuous: most of the energy went into the body, a tenth of it dissipated by breaking
        assert IMP_E0 - rows[-1]["f_en[4]"] > 0.7 * IMP_E0
        assert rows[-1]["f_en[3]"] > 0.05 * IMP_E0
        assert max(r["f_en[5]"] for r in rows) > 1e-3 * IMP_E0
        # the breaking-step work is needed: without it the balance would be off by far more
        assert rows[-1]["f_en[12]"] > 10 * worst[-1] * IMP_E0
        step_work.append(rows[-1]["f_en[12]"] / IMP_E0)
    # measured: residual 1.55e-4 and 5.7e-5 of the impactor's energy (without breaking 1.79e-4
    # and 3.7e-5: dt^2; with breaking other bonds break at another dt); the breaking-step work
    # is first order in dt: 4.46e-3 and 2.23e-3
    assert worst[0] < 3e-4 and worst[0] / worst[1] > 2.0, worst
    assert 1.6 < step_work[0] / step_work[1] < 2.5, step_work


def test_kinematic_contact_loss(run, plugin):
    """Kinematic contact is perfectly inelastic: the residual is negative, the energy the contact
    removed (the normal relative velocity of the particles it stops). It does not vanish with dt
    (it is no integration error): measured -1.96 % of the impactor's energy at dt = 5e-8 s and
    -2.22 % at 2.5e-8 s, without breaking."""
    loss = []
    for dt, steps in ((5e-8, 1200), (2.5e-8, 2400)):
        rows = thermo_rows(run(impact(plugin, "kinematic", 1.0, dt, steps))[0])
        res = np.array([r["f_en[8]"] for r in rows])
        assert res[-1] < 0
        assert all(r["f_en[5]"] == 0 for r in rows)
        # once the contact has ended (the impactor bounced off), the loss stays put
        late = [r for r in rows if r["Step"] >= steps // 2]
        assert all(r["f_imp[10]"] == 0 for r in late)
        assert max(res[len(res) // 2:]) - min(res[len(res) // 2:]) < 2e-4 * IMP_E0
        loss.append(-res[-1] / IMP_E0)
    assert 0.01 < loss[0] < 0.03 and 0.01 < loss[1] < 0.03, loss
    assert loss[1] / loss[0] > 0.8, loss


# ---- 4. restart onto another rank count keeps the accumulated dissipation ----------------------

def test_restart_keeps_dissipation_and_reference(run, plugin):
    first = split_bar(plugin, "peri/pmb", dump=0, tail="run 30\nwrite_restart r.bin\nrun 60\n")
    ref, wd = run(first)
    ref_rows = thermo_rows(ref)
    at30 = [r for r in ref_rows if r["Step"] == 30]
    coeff = next(line for line in first.splitlines() if line.startswith("pair_coeff"))
    thermo = next(line for line in first.splitlines() if line.startswith("thermo_style"))
    cont = (f"units si\natom_style peri\nplugin load {plugin}\nread_restart {wd / 'r.bin'}\n"
            f"lattice sc {DX}\npair_style peri/pmb\n{coeff}\nneighbor 0.0001 bin\nfix 1 all nve\n"
            "fix dtc all peri/timestep set 0.25\nfix en all peri/energy peratom 1\n"
            f"compute dsum all reduce sum f_en[2]\n{thermo}\nthermo_modify format float %.17g\n"
            "thermo 1\nrun 60\n")
    log, _ = run(cont, nprocs=2)
    rows = thermo_rows(log)
    assert rows[0]["Step"] == 30
    # the split without a restart: its first part ends at step 30, its second part's setup too
    mid = at30[-1]
    assert mid["f_en[3]"] > 0.1 * mid["f_en[6]"]          # bonds had broken before the restart
    for key in ("f_en[3]", "f_en[9]", "f_en[10]", "f_en[12]", "f_en[6]", "f_en[8]"):
        assert rows[0][key] == pytest.approx(mid[key], rel=1e-12, abs=1e-12 * mid["f_en[6]"]), key
    assert rows[0]["c_dsum"] * VOL == pytest.approx(mid["f_en[3]"], rel=1e-10)
    # and it goes on as the same split without a restart would
    last = ref_rows[-1]
    assert rows[-1]["Step"] == last["Step"] == 90
    for key in ("f_en[3]", "f_en[9]", "f_en[1]", "f_en[2]", "f_en[8]"):
        assert rows[-1][key] == pytest.approx(last[key], rel=1e-9, abs=1e-9 * last["f_en[6]"]), key


def test_restart_without_lattice_is_refused(run, fails, plugin):
    # after read_restart the lattice is "none 1.0" until a lattice command: PERI's spacing would be
    # 1 m, the partial volumes of the bonds near the horizon wrong and the strain energy 40 % low
    first = split_bar(plugin, "peri/pmb", dump=0, tail="run 5\nwrite_restart r.bin\n")
    _, wd = run(first)
    coeff = next(line for line in first.splitlines() if line.startswith("pair_coeff"))
    cont = (f"units si\natom_style peri\nplugin load {plugin}\nread_restart {wd / 'r.bin'}\n"
            f"pair_style peri/pmb\n{coeff}\nneighbor 0.0001 bin\nfix 1 all nve\n"
            "fix en all peri/energy\nrun 1\n")
    assert "Fix peri/energy requires a lattice command giving the particle spacing" in fails(cont)


# ---- 5. bad input ----------------------------------------------------------------------------

@pytest.mark.parametrize("args,message", [
    ("every 2 every 3", "every: given twice"),
    ("impactor imp peratom 2 impactor imp", "impactor: given twice"),
    ("foo 1", "Unknown fix peri/energy keyword 'foo'"),
    ("every 0", "every: must be an integer of at least 1, not 0"),
    ("every 2.5", "every: expects an integer, not '2.5'"),
    ("peratom -1", "peratom: must be an integer of at least 1, not -1"),
    ("every 2 peratom 3", "peratom 3 must be a multiple of every 2"),
    ("impactor", "impactor: needs 1 value(s)"),
    ("impactor nope", "fix nope does not exist"),
    ("impactor 1", "fix 1 is nve, not peri/impactor"),
])
def test_bad_input(fails, plugin, args, message):
    s = body(plugin, "peri/pmb", 6, 6, 6) + "fix 1 all nve\n" + f"fix en all peri/energy {args}\nrun 0\n"
    assert message in fails(s)


def test_wrong_styles(fails, plugin):
    s = body(plugin, "peri/pmb", 6, 6, 6)
    eps = s.replace("pair_style peri/pmb", "pair_style peri/eps")
    eps = "\n".join(f"pair_coeff * * 1.0e11 5.0e10 {DELTA} 0.01 0.0 1e9" if line.startswith("pair_coeff")
                    else line for line in eps.splitlines()) + "\n"
    assert "requires pair_style peri/pmb, peri/pmb/omp or peri/pmb/fast, or peri/lps" in \
        fails(eps + "fix en all peri/energy\nrun 0\n")
    atomic = (f"plugin load {plugin}\nunits si\natom_style atomic\nlattice sc {DX}\n"
              "region b block 0 2 0 2 0 2\ncreate_box 1 b\nfix en all peri/energy\n")
    assert "requires atom_style peri" in fails(atomic)


def test_budget_plot_tool(run, plugin):
    """python3 -m pericrack energy plot reads a fix ave/time file of the fix's values."""
    import subprocess
    from conftest import PERICRACK
    tail = "variable t equal time\nfix eb all ave/time 10 1 10 v_t f_en[*] file budget.txt\nrun 40\n"
    _, wd = run(split_bar(plugin, "peri/pmb", dump=0, tail=tail))
    out = subprocess.run([*PERICRACK, "energy", "plot",
                          str(wd / "budget.txt")], capture_output=True, text=True, check=True).stdout
    assert (wd / "budget.png").stat().st_size > 10000
    header, _, row = (line.split("|")[1:-1] for line in out.splitlines()[:3])
    assert header[0].strip() == "time [us]" and len(row) == 8
    last = np.loadtxt(wd / "budget.txt")[-1]
    assert float(row[1]) == pytest.approx(last[2], rel=1e-4)      # kinetic
    assert float(row[3]) == pytest.approx(last[4], rel=1e-4)      # dissipated
    assert last[4] > 0


@pytest.mark.parametrize("nprocs", [1, 2])
def test_renumbered_atoms_are_refused(run, fails, plugin, nprocs):
    """delete_atoms renumbers the atom IDs (compress yes, its default) that PERI's bond families
    store: every bond then joins other atoms (the strain energy jumped 98 J -> 3,707 J). LAMMPS
    does not see it; fix peri/energy and fix peri/timestep stop. compress no keeps the IDs."""
    base = body(plugin, "peri/pmb", 8, 6, 4) + "fix 1 all nve\nfix dtc all peri/timestep set 0.25\n" \
        "fix en all peri/energy\nrun 2\nregion corner block INF 1.5 INF 1.5 INF INF units lattice\n"
    msg = fails(base + "delete_atoms region corner\nrun 2\n", nprocs=nprocs)
    assert "the atom IDs were renumbered after the families were built" in msg
    assert "compress no" in msg
    run(base + "delete_atoms region corner compress no\nrun 2\n", nprocs=nprocs)
