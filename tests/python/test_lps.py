"""pericrack's styles with LAMMPS' state-based peri/lps (and peri/ves, peri/eps): the weighted volume
after fix peri/precut's cuts against brute-force sums over the remaining bonds, the dilatation at a
cut against a body with a free surface there."""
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
