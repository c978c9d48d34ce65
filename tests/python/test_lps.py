"""pericrack's styles with LAMMPS' state-based peri/lps (and peri/ves, peri/eps): the weighted volume
after fix peri/precut's cuts against brute-force sums over the remaining bonds, the dilatation at a
cut against a body with a free surface there; fix peri/timestep's LPS bound against a brute-force
sum and against runs; fix peri/energy's LPS strain energy against numpy, the pair's tally and
conservation; compute crack/tip and fix peri/impactor on an LPS body."""
import math

import numpy as np
import pytest

from peri_setup import lps_block

DX = 0.002
DELTA = 3.015 * DX
NY = NZ = 6


def read_dump(path):
    """The last snapshot of a sorted `dump custom` file as a 2-D array."""
    lines = path.read_text().splitlines()
    start = max(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    return np.array([[float(v) for v in l.split()] for l in lines[start:]])


def dilatation_deck(plugin, nx, fixes="", displace="", style="peri/lps", origin=(0, 0, 0)):
    """A block, its bonds built (run 0) with the reference positions dumped, then displaced and
    evaluated: its dilatation per atom (compute dilatation/atom) in ref.txt and th.txt."""
    return lps_block(nx, NY, NZ, DX, plugin=plugin, style=style, origin=origin) + fixes + f"""
compute th all dilatation/atom
dump r all custom 1 ref.txt id x y z
dump_modify r sort id format float %.17g
run 0
undump r
{displace}
dump d all custom 1 th.txt id c_th x y z
dump_modify d sort id format float %.17g
run 0
"""


def lambda_factor(r):
    """PERI's partial-volume factor: 1 inside, falling linearly over the last lattice spacing
    centred on the horizon."""
    return np.where(np.abs(r - DELTA) <= 0.5 * DX, (DELTA + 0.5 * DX - r) / DX, 1.0)


CUT_X = 5.5    # the cut plane x = 5.5 lattice spacings, through the whole block


@pytest.mark.parametrize("mode,nprocs", [("intact", 1), ("all", 1), ("intact", 2)])
def test_weighted_volume_is_the_sum_over_the_remaining_bonds(run, plugin, mode, nprocs):
    """Random displacements after a plane cut: the host's dilatation is 3 / m_i times the sum over
    the intact bonds of omega r0 e V lambda. With the numerator summed here from the positions, the
    host's m_i = 3 x numerator / theta_i must be the brute-force sum of omega |xi|^2 V lambda over
    the bonds the cut left (wvolume intact) or over all bonds (wvolume all)."""
    nx = 12
    fixes = f"fix cut all peri/precut plane {CUT_X} 0 0 1 0 0 0 1 0 100 100 wvolume {mode}\n"
    _, d = run(dilatation_deck(plugin, nx, fixes, f"displace_atoms all random {1e-3 * DX} {1e-3 * DX} "
                                                   f"{1e-3 * DX} 4411 units box"), nprocs=nprocs)
    ref, now = read_dump(d / "ref.txt"), read_dump(d / "th.txt")
    assert (ref[:, 0] == now[:, 0]).all()
    x0, x, theta = ref[:, 1:4], now[:, 2:5], now[:, 1]
    r0 = np.linalg.norm(x0[None, :, :] - x0[:, None, :], axis=2)
    r = np.linalg.norm(x[None, :, :] - x[:, None, :], axis=2)
    bonded = (r0 > 0) & (r0 <= DELTA * (1 + 1e-12))
    side = x0[:, 0] > CUT_X * DX
    intact = bonded & (side[:, None] == side[None, :])
    vol = DX ** 3
    lam = lambda_factor(r0)
    omega = np.where(bonded, 1.0 / np.where(r0 > 0, r0, 1.0), 0.0)
    w = omega * r0 ** 2 * vol * lam                               # omega |xi|^2 V lambda
    m_intact, m_all = (w * intact).sum(axis=1), (w * bonded).sum(axis=1)
    numerator = (omega * r0 * (r - r0) * vol * lam * intact).sum(axis=1)
    m_host = 3.0 * numerator / theta
    want = m_intact if mode == "intact" else m_all
    np.testing.assert_allclose(m_host, want, rtol=1e-8)
    # the cut matters: three layers of atoms on each side have lost bonds, the nearest two many
    dist = np.abs(x0[:, 0] - CUT_X * DX)
    assert (m_intact[dist < 3 * DX] < m_all[dist < 3 * DX]).all()
    assert (m_intact[dist < 2 * DX] < 0.9 * m_all[dist < 2 * DX]).all()
    assert (m_intact[dist > 3 * DX] == m_all[dist > 3 * DX]).all()


@pytest.mark.parametrize("style", ["peri/lps", "peri/ves", "peri/eps"])
def test_plane_cut_leaves_the_dilatation_of_a_free_surface(run, plugin, style):
    """A block stretched by 0.1 % along x, cut through at x = 5.5 (wvolume intact): every atom on
    either side has the dilatation of the same atom in a block that ends there (built with the
    surface). With the weighted volume of all bonds (wvolume all) the atoms next to the cut have
    less."""
    stretch = f"displace_atoms all ramp x 0 {1e-3 * 11 * DX} x 0 {11 * DX} units box\n"
    cut = f"fix cut all peri/precut plane {CUT_X} 0 0 1 0 0 0 1 0 100 100"
    theta = {}
    for mode in ("intact", "all"):
        _, d = run(dilatation_deck(plugin, 12, f"{cut} wvolume {mode}\n", stretch, style))
        theta[mode] = dict(ref=read_dump(d / "ref.txt"), th=read_dump(d / "th.txt"))
    halves = []
    for origin, nx in (((0, 0, 0), 6), ((6, 0, 0), 6)):
        # the same stretch field: u_x = 1e-3 x over the block's own atoms
        own = f"displace_atoms all ramp x {1e-3 * origin[0] * DX} {1e-3 * (origin[0] + 5) * DX} x " \
              f"{origin[0] * DX} {(origin[0] + 5) * DX} units box\n"
        _, d = run(dilatation_deck(plugin, nx, "", own, style, origin=origin))
        halves.append(dict(ref=read_dump(d / "ref.txt"), th=read_dump(d / "th.txt")))

    def by_position(res):
        return {tuple(np.round(p / DX).astype(int)): t for p, t in zip(res["ref"][:, 1:4], res["th"][:, 1])}

    cutb = by_position(theta["intact"])
    allb = by_position(theta["all"])
    free = {}
    for h in halves:
        free.update(by_position(h))
    assert len(free) == len(cutb) == 12 * NY * NZ
    got = np.array([cutb[k] for k in sorted(free)])
    want = np.array([free[k] for k in sorted(free)])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-15)
    # the surface matters: the atoms next to it dilate otherwise than those in the middle
    mid, face = free[(2, 3, 3)], free[(5, 3, 3)]
    assert abs(face - mid) > 0.05 * abs(mid)
    # all bonds in m_i: the atoms next to the cut see a smaller dilatation than at a free surface
    assert allb[(5, 3, 3)] < 0.9 * free[(5, 3, 3)] and allb[(6, 3, 3)] < 0.9 * free[(6, 3, 3)]
    assert allb[(0, 3, 3)] == pytest.approx(free[(0, 3, 3)], rel=1e-9)


# ---- fix peri/timestep ----------------------------------------------------------------------------

THERMO_DT = "thermo_style custom step dt f_dtc[1] f_dtc[3]\nthermo_modify format float %.17g\n"


def dt_rows(log):
    import re
    return [tuple(float(v) for v in r) for r in
            re.findall(r"^\s+(\d+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$", log, re.M)]


@pytest.mark.parametrize("poisson,nprocs", [(0.3, 1), (0.3, 2), (0.2, 1)])
def test_lps_stable_step_is_the_brute_force_bound(run, plugin, poisson, nprocs):
    """A block with free surfaces, one face pre-cut: the fix's bound against the LPS form of
    Silling and Askari's bound summed here over all particle pairs (docs/reference/
    fix_peri_timestep.md): S_i = sum_j 15 G omega (1/m_i + 1/m_j) V lambda + |K - 5G/3| (g_i^2 +
    sum_j 3 omega r0 V lambda g_j / m_j), g_i = 3 / m_i sum_j omega r0 V lambda, dt = sqrt(2 rho / S)."""
    from peri_setup import RHO, lps_moduli
    nx, ny, nz = 9, 7, 6
    text = lps_block(nx, ny, nz, DX, plugin=plugin, poisson=poisson)
    text += f"fix cut all peri/precut plane {CUT_X - 2} 0 0 1 0 0 0 1 0 100 100\n"
    text += "fix dtc all peri/timestep\n" + THERMO_DT
    text += "dump d all custom 1 atoms.txt id x y z\ndump_modify d sort id format float %.17g\nrun 0\n"
    log, d = run(text, nprocs=nprocs)
    step, dt, dt_crit, binding = dt_rows(log)[-1]
    a = read_dump(d / "atoms.txt")
    ids, x = a[:, 0].astype(int), a[:, 1:4]
    r0 = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    side = x[:, 0] > (CUT_X - 2) * DX
    bond = (r0 > 0) & (r0 <= DELTA * (1 + 1e-12)) & (side[:, None] == side[None, :])
    lam = lambda_factor(r0)
    vol = DX ** 3
    omega = np.where(bond, 1.0 / np.where(r0 > 0, r0, 1.0), 0.0)
    m = (omega * r0 ** 2 * vol * lam).sum(axis=1)
    g = 3.0 / m * (omega * r0 * vol * lam).sum(axis=1)
    k, gsh = lps_moduli(poisson)
    springs = (15 * gsh * omega * (1 / m[:, None] + 1 / m[None, :]) * vol * lam).sum(axis=1)
    partners = (3 * omega * r0 * vol * lam * (g / m)[None, :]).sum(axis=1)
    s = springs + abs(k - 5 * gsh / 3) * (g ** 2 + partners)
    each = np.sqrt(2 * RHO / s)
    assert dt_crit == pytest.approx(each.min(), rel=1e-10)
    assert each[ids == int(binding)][0] == pytest.approx(dt_crit, rel=1e-10)
    # the dilatation part matters away from nu = 1/4: without it the bound would be larger
    assert np.sqrt(2 * RHO / springs).min() > 1.02 * dt_crit


@pytest.mark.parametrize("frac,stable", [(0.9, True), (2.0, True), (2.6, False)])
def test_lps_stable_below_the_bound_unstable_well_above(run, plugin, frac, stable):
    """As for PMB (test_timestep.py): a periodic block at nu = 0.3 with every mode excited stays
    bounded below the LPS bound and up to 2.0 x it, and blows up at 2.6 x (a scan of this deck at
    1000 steps: bounded at 2.2 x, energy 7e14 x its start at 2.4 x)."""
    import math
    import re
    text = lps_block(10, 10, 10, DX, plugin=plugin, boundary="p p p", s0=1.0) + f"""
fix dtc all peri/timestep set {frac} limit 4.0 finite 0
velocity all create 1e20 4928 dist gaussian
fix 1 all nve
thermo 60
thermo_style custom step etotal
thermo_modify format float %.6g lost ignore
run 600
"""
    log, _ = run(text)
    e = [float(v) for v in re.findall(r"^\s+\d+\s+(\S+)\s*$", log, re.M)]
    if stable:
        assert len(e) == 11 and max(e) < (1.2 if frac < 1 else 3.0) * e[0]
    else:
        assert len(e) < 11 or not all(math.isfinite(v) for v in e) or max(e) > 100 * e[0]

# ---- fix peri/energy ------------------------------------------------------------------------------

def test_lps_strain_energy_against_numpy_and_the_pairs_tally(run, plugin):
    """Random displacements of a small block (deviatoric and volumetric parts both present): the
    fix's strain energy density per atom against W_i = K theta^2 / 2 + (15 G / 2 m) sum omega (e^d)^2
    V lambda summed here over all pairs, and its total against the pair's own tally: peri/lps's
    pe/atom is K theta^2 / 2 + half the deviatoric part (lps.h), so sum V (2 pe - K theta^2 / 2)
    with theta from compute dilatation/atom is the same W."""
    from peri_setup import lps_moduli
    k, g = lps_moduli(0.3)
    # fix peri/timestep builds the bond families before the first force evaluation: on 29Sep2021
    # peri/lps leaves the critical stretch of an atom without bonds unset there, so without it the
    # next run breaks the stretched bonds (docs/hosts.md)
    text = lps_block(7, 6, 5, DX, plugin=plugin, s0=1.0) + "fix en all peri/energy peratom 1\n"
    text += "fix dtc all peri/timestep\n"
    text += "compute th all dilatation/atom\ncompute pe all pe/atom\n"
    text += "dump r all custom 1 ref.txt id x y z\ndump_modify r sort id format float %.17g\nrun 0\nundump r\n"
    text += f"displace_atoms all random {2e-3 * DX} {2e-3 * DX} {2e-3 * DX} 991 units box\n"
    text += "thermo_style custom step f_en[2]\nthermo_modify format float %.17g\n"
    text += "dump d all custom 1 now.txt id x y z f_en[1] c_th c_pe\n"
    text += "dump_modify d sort id format float %.17g\nrun 0\n"
    log, d = run(text)
    import re
    strain = float(re.findall(r"^\s+0\s+(\S+)\s*$", log, re.M)[-1])
    ref, now = read_dump(d / "ref.txt"), read_dump(d / "now.txt")
    x0, x = ref[:, 1:4], now[:, 1:4]
    w_fix, theta_host, pe_host = now[:, 4], now[:, 5], now[:, 6]
    r0 = np.linalg.norm(x0[None, :, :] - x0[:, None, :], axis=2)
    r = np.linalg.norm(x[None, :, :] - x[:, None, :], axis=2)
    bond = (r0 > 0) & (r0 <= DELTA * (1 + 1e-12))
    vol = DX ** 3
    lam = lambda_factor(r0)
    omega = np.where(bond, 1.0 / np.where(r0 > 0, r0, 1.0), 0.0)
    m = (omega * r0 ** 2 * vol * lam).sum(axis=1)
    e = np.where(bond, r - r0, 0.0)
    theta = 3.0 / m * (omega * r0 * e * vol * lam).sum(axis=1)
    ed = e - theta[:, None] * r0 / 3.0
    dev = 15 * g / (2 * m) * (omega * ed ** 2 * vol * lam).sum(axis=1)
    w = k * theta ** 2 / 2 + dev
    np.testing.assert_allclose(theta_host, theta, rtol=1e-7)
    np.testing.assert_allclose(w_fix, w, rtol=1e-7)
    assert strain == pytest.approx(w.sum() * vol, rel=1e-9)
    # both parts are there: the test tells a wrong factor on either
    assert 0.2 < dev.sum() / w.sum() < 0.98
    from_pair = (2 * pe_host - k * theta_host ** 2 / 2) * vol
    assert from_pair.sum() == pytest.approx(strain, rel=1e-9)
    np.testing.assert_allclose(2 * pe_host - k * theta_host ** 2 / 2, w_fix, rtol=1e-7)
    # and the pair's pe/atom itself is not W (it is short of half the deviatoric part)
    assert (pe_host * vol).sum() < 0.9 * strain


def test_lps_energy_is_conserved_without_breaking(run, plugin):
    """The fundamental longitudinal mode of a free bar (v_x = v0 cos(pi x / L), no bond breaks, half
    the stable step), at nu = 0.3 so that both parts of W work: kinetic plus strain energy (of W,
    whose derivative is the pair's force) stay within 1e-3 of the start while the energy goes back
    and forth between the two; 2 ranks give the serial budget."""
    import re
    nx = 30
    text = lps_block(nx, 4, 4, DX, plugin=plugin, s0=1.0) + f"""
variable vx atom 2.0*cos(PI*(x+{DX / 2})/{nx * DX})
velocity all set v_vx 0 0 units box
fix 1 all nve
fix dtc all peri/timestep set 0.5
fix en all peri/energy
thermo 10
thermo_style custom step f_en[1] f_en[2] f_en[8] f_en[9]
thermo_modify format float %.17g
run 400
"""
    budgets = []
    for nprocs in (1, 2):
        log, _ = run(text, nprocs=nprocs)
        budgets.append(np.array([[float(v) for v in r] for r in
                                 re.findall(r"^\s+(\d+)" + 4 * r"\s+([-+.eE\d]+)" + r"\s*$", log, re.M)]))
    rows = budgets[0]
    ke, strain, residual, broken = rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4]
    e0 = ke[0]
    assert len(rows) == 41 and broken.max() == 0
    assert strain.max() > 0.9 * e0 and ke.min() < 0.1 * e0
    assert np.abs(residual).max() < 1e-3 * e0
    np.testing.assert_allclose(budgets[1][:, 1:3], rows[:, 1:3], rtol=1e-9)


# ---- compute crack/tip and fix peri/impactor ------------------------------------------------------

def as_lps(text, poisson=0.3):
    """A PMB deck of peri_setup.block() turned into the same body under peri/lps (same horizon,
    critical stretch and alpha; K and G of the steel at `poisson`)."""
    import re
    from peri_setup import lps_moduli
    k, g = lps_moduli(poisson)
    text = text.replace("pair_style peri/pmb\n", "pair_style peri/lps\n")
    return re.sub(r"^pair_coeff \* \* \S+ (\S+) (\S+) (\S+)$", rf"pair_coeff * * {k:.10e} {g:.10e} \1 \2 \3",
                  text, flags=re.M)


@pytest.mark.parametrize("nprocs", [1, 2])
def test_crack_tip_follows_an_lps_crack(run, plugin, nprocs):
    """test_crack_tip.py's opening crack (a prescribed opening, stage by stage; bonds break by the
    critical stretch, which is geometric) under peri/lps: the compute gives the tip, length, path,
    speed, member count, initiation and edge times of the brute-force oracle, as under PMB."""
    import test_crack_tip as tc
    # fix peri/timestep builds the families before the first force evaluation (docs/hosts.md:
    # 29Sep2021's peri/lps would otherwise break every stretched bond in the second run)
    text = as_lps(tc.opening_script(plugin)).replace("run 0\n", "fix dtc all peri/timestep\nrun 0\n", 1)
    assert "peri/lps" in text and "peri/pmb" not in text and "peri/timestep" in text
    _, wd = run(text, nprocs=nprocs)
    rws = tc.rows(wd)
    t_init, t_edge = tc.check_rows_against(rws, tc.opening_oracle())
    assert t_init > 0 and t_edge > t_init and rws[-1]["n"] > 20


@pytest.mark.parametrize("contact,geom", [("kinematic", "face-on"), ("penalty", "face-on")])
def test_impactor_momentum_under_lps(run, plugin, monkeypatch, contact, geom):
    """test_impactor.py's oblique hits of a block under peri/lps: momentum of body plus impactor
    conserved every step to round-off, contact made, the impactor's kinetic energy and impulse
    equal to what the body's particles took (its assertions, run on the LPS body)."""
    import test_impactor as ti
    from peri_setup import block
    monkeypatch.setattr(ti, "block", lambda *a, **k: as_lps(block(*a, **k)))
    assert "peri/lps" in ti.oblique_script(plugin, contact)
    ti.test_momentum_conserved_every_step(run, plugin, contact, geom)


def test_impactor_energy_budget_under_lps(run, plugin):
    """Penalty contact, no breaking, on the LPS body: fix peri/energy's total (body kinetic and LPS
    strain energy, impactor kinetic and contact energy) stays within 1e-3 of the impactor's
    kinetic energy at the start while half of it goes into the body."""
    import re
    import test_impactor as ti
    from peri_setup import block
    s = as_lps(block(8, 8, 8, dx=DX, plugin=plugin, s0=1.0))
    s += "timestep 5e-8\nfix 1 all nve\n" + ti.impactor_cmd("penalty", **ti.OBLIQUE)
    s += "fix en all peri/energy impactor imp\n"
    s += "thermo_style custom step f_en[6] f_en[8] f_en[4] f_en[2]\nthermo_modify format float %.17g\n"
    s += "thermo 20\nrun 1200\n"
    log, _ = run(s)
    rows = np.array([[float(v) for v in r] for r in
                     re.findall(r"^\s+(\d+)" + 4 * r"\s+([-+.eE\d]+)" + r"\s*$", log, re.M)])
    e0 = 0.5 * ti.OBLIQUE["mass"] * sum(v * v for v in ti.OBLIQUE["velocity"])
    assert rows[0, 1] == pytest.approx(e0, rel=1e-12)
    assert rows[:, 3].min() < 0.8 * e0 and rows[:, 4].max() > 1e-3 * e0
    assert np.abs(rows[:, 2]).max() < 1e-3 * e0



# ---- potentials/maraging_steel_lps.in -----------------------------------------------------------

@pytest.mark.parametrize("poisson", [0.25, 0.3])
def test_lps_steel_keeps_the_papers_fracture_energy(run, plugin, poisson):
    """The LPS steel: K = E / (3 (1 - 2 nu)), G = E / (2 (1 + nu)) of E = 191 GPa, and a critical
    stretch whose G0 by the LPS relation (3 G + 26/45 (K - 5G/3)) delta s0^2 is the paper's PMB
    G0 = 9 K_pmb delta_ref s0_ref^2 / 5; at nu = 0.25 that is the PMB deck's own s0. The deck
    runs (peri/lps with fix peri/timestep)."""
    import re
    from peri_setup import E, lps_moduli
    root = __import__("pathlib").Path(__file__).resolve().parents[2]
    dx = 0.001

    def deck(potential, extra=""):
        return (f"units si\nboundary s s s\natom_style peri\natom_modify map array\nlattice sc {dx}\n"
                "region box block -0.5 5.5 -0.5 5.5 -0.5 4.5 units lattice\ncreate_box 1 box\n"
                f"create_atoms 1 box\nplugin load {plugin}\nvariable dx equal {dx}\n{extra}"
                f"include {root / 'potentials' / potential}\n"
                'print "COEFF ${s0_steel} ${delta}" screen yes\n')
    log, _ = run(deck("maraging_steel_lps.in", f"variable nu_steel index {poisson}\n") +
                 'print "MODULI ${K_steel} ${G_steel}"\nfix dtc all peri/timestep set 0.5\nfix 1 all nve\nrun 5\n')
    s0, delta = map(float, re.search(r"^COEFF (\S+) (\S+)", log, re.M).groups())
    k, g = map(float, re.search(r"^MODULI (\S+) (\S+)", log, re.M).groups())
    want_k, want_g = lps_moduli(poisson)
    assert k == pytest.approx(want_k, rel=1e-12) and g == pytest.approx(want_g, rel=1e-12)
    assert "pair_style peri/lps" in log
    g0_paper = 9 * (2 * E / 3) * 3.015e-3 * 0.01 ** 2 / 5
    assert (3 * g + 26 / 45 * (k - 5 * g / 3)) * delta * s0 ** 2 == pytest.approx(g0_paper, rel=1e-12)
    pmb_log, _ = run(deck("maraging_steel.in"))
    s0_pmb = float(re.search(r"^COEFF (\S+)", pmb_log, re.M).group(1))
    if poisson == 0.25:
        assert s0 == pytest.approx(s0_pmb, rel=1e-12)
    else:
        assert s0 == pytest.approx(s0_pmb * math.sqrt(1.2 * E / (3 * g + 26 / 45 * (k - 5 * g / 3))), rel=1e-12)
        assert 0.97 < s0 / s0_pmb < 0.98


def test_periodic_body_weighted_volume_with_the_minimum_image(run, plugin):
    """A fully periodic block stretched uniformly by 0.1 % (change_box ... remap): every particle's
    dilatation is 3 x 0.001 when m_i is the sum over its own bonds. PERI's sum at the build takes
    the reference vector without the minimum image, so without fix peri/precut the particles within
    a horizon of the box faces show less; with a plane cut and `wvolume intact` (m_i summed again,
    with the minimum image) every particle, the cut's neighbours included, has 3 x 0.001: exactly
    where no bond crosses a box face, within 0.5 % where one does (the host's dilatation takes the
    reference vector's minimum image in the stretched box, which shifts omega of those bonds)."""
    def thetas(fixes):
        text = lps_block(10, 10, 10, DX, plugin=plugin, boundary="p p p") + fixes + """
compute th all dilatation/atom
run 0
change_box all x scale 1.001 y scale 1.001 z scale 1.001 remap
dump d all custom 1 th.txt id c_th
dump_modify d sort id format float %.17g
run 0
"""
        _, d = run(text)
        return read_dump(d / "th.txt")[:, 1]
    host = thetas("")
    cut = thetas(f"fix cut all peri/precut plane {CUT_X - 1} 0 0 1 0 0 0 1 0 100 100\n")
    kept = thetas(f"fix cut all peri/precut plane {CUT_X - 1} 0 0 1 0 0 0 1 0 100 100 wvolume all\n")
    np.testing.assert_allclose(cut, 3e-3, rtol=5e-3)
    assert (np.abs(cut / 3e-3 - 1) < 1e-9).sum() >= 60    # the particles none of whose bonds cross a face
    assert host.max() == pytest.approx(3e-3, rel=1e-9) and host.min() < 0.5 * 3e-3
    assert kept.min() < 0.5 * 3e-3


# ---- the critical stretch for a given G0: a split bar -------------------------------------------

def lps_lattice_g0(s0, poisson):
    """The G0 of lps.h's relation on the simple-cubic lattice, per unit area of a lattice plane:
    every bond across the plane at s0, no other bond stretched. The pairwise part (15 G / m) omega
    (s0 |xi|)^2 V V per crossing bond, and (K - 5G/3) theta^2 / 2 V at each point of the layers
    beside the plane, theta = 3 s0 / m sum_crossing |xi| V lambda; m the interior family's."""
    import itertools
    from peri_setup import lps_moduli
    k, g = lps_moduli(poisson)
    n = 4
    offs = [o for o in itertools.product(range(-n, n + 1), repeat=3) if sum(c * c for c in o) > 0]
    r = {o: math.sqrt(sum(c * c for c in o)) * DX for o in offs}
    fam = [o for o in offs if r[o] <= DELTA * (1 + 1e-12)]
    lam = {o: float(lambda_factor(np.array(r[o]))) for o in fam}
    vol = DX ** 3
    m = sum(r[o] * vol * lam[o] for o in fam)
    pair = sum(o[0] * 15 * g / m * (s0 * r[o]) ** 2 / r[o] * vol * vol * lam[o] for o in fam if o[0] > 0) / DX ** 2
    dil = 0.0
    for layer in range(1, n + 1):    # the points `layer` spacings from the plane, both sides
        theta = 3 * s0 / m * sum(r[o] * vol * lam[o] for o in fam if o[0] >= layer)
        dil += 2 * 0.5 * (k - 5 * g / 3) * theta ** 2 * vol / DX ** 2
    return pair + dil, pair


def test_split_bar_releases_the_lps_g0_at_both_poisson_ratios(run, plugin):
    """test_energy.py's bar whose halves fly apart at +-50 m/s (periodic across its section, so a
    peri/precut fix far from the bar sums m_i again with the minimum image), under peri/lps: the
    energy the split takes from the body, E0 - (kinetic + LPS strain energy) once the halves are
    apart, per unit cross-section, over the lattice G0 of the relation at the same s0. The ratio is
    the same at nu = 0.25 and 0.3 (the run's overshoot above s0 makes it > 1, as under PMB, where
    the same measure gives 1.128), and it is not without the relation's dilatation term."""
    import test_energy as te
    ratios, pairwise = [], []
    for poisson in (0.25, 0.3):
        text = as_lps(te.split_bar(plugin, "peri/pmb", dump=0), poisson)
        text = text.replace("fix 1 all nve\n", "fix 1 all nve\nfix fixm all peri/precut units box "
                            "plane 1 1 1 1 0 0 0 1 0 0.001 0.001\n", 1)
        log, _ = run(text)
        rows = te.thermo_rows(log)
        area = te.SPLIT_N[1] * te.SPLIT_N[2] * DX * DX
        e0 = rows[0]["f_en[1]"] + rows[0]["f_en[2]"]
        released = (e0 - rows[100]["f_en[1]"] - rows[100]["f_en[2]"]) / area
        assert rows[100]["f_en[9]"] >= 70 * te.SPLIT_N[1] * te.SPLIT_N[2]    # the bar is apart
        g_lat, g_pair = lps_lattice_g0(te.S0, poisson)
        ratios.append(released / g_lat)
        pairwise.append(released / g_pair)
    # measured: 1.157 and 1.162
    assert 1.05 < ratios[0] < 1.25 and ratios[1] == pytest.approx(ratios[0], rel=0.02), ratios
    # the pairwise part alone (3 G delta s0^2) would be 10 % off at nu = 0.3
    assert pairwise[1] / pairwise[0] > 1.08, pairwise
