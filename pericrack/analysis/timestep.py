"""Stable explicit time step of bond-based PMB peridynamics (Silling and Askari 2005).

    dt_crit = sqrt(2 rho / sum_j V_j c / |xi_j|)

summed over the family of an interior point of the lattice, with the partial-volume factor that
`pair_style peri/pmb` applies to partners within half a lattice spacing of the horizon (so the sum
is the stiffness the pair style really uses). Surface points have smaller families, hence larger
limits: the interior value is the binding one.

Importable (stable_timestep(), family(), micromodulus()) and a command line:
    /usr/bin/python3 -m pericrack timestep --dx 0.001 --m 3.015 --E 191e9 --rho 8000 [--lattice sc]
prints dt_crit in seconds (and the family size)."""
import argparse
import itertools
import math

BASIS = {
    "sc": [(0, 0, 0)],
    "bcc": [(0, 0, 0), (0.5, 0.5, 0.5)],
    "fcc": [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)],
}


def micromodulus(E, delta):
    """Bond-based 3-D PMB at nu = 1/4: c = 18 K / (pi delta^4) = 12 E / (pi delta^4)."""
    return 12.0 * E / (math.pi * delta ** 4)


def family(a, delta, lattice="sc"):
    """Bond lengths |xi| from an interior point to its partners on the lattice of cube edge a
    (partners with |xi| <= delta, as PERI builds the families)."""
    basis = BASIS[lattice]
    n = int(math.ceil(delta / a)) + 1
    lengths = []
    for i, j, k in itertools.product(range(-n, n + 1), repeat=3):
        for bx, by, bz in basis:
            r = a * math.sqrt((i + bx) ** 2 + (j + by) ** 2 + (k + bz) ** 2)
            if 0.0 < r <= delta:
                lengths.append(r)
    return lengths


def horizon_scale(r, delta, lc):
    """peri/pmb's partial-volume factor: linear from 1 to 0 over the last lattice spacing."""
    half = 0.5 * lc
    if abs(r - delta) <= half:
        return -r / (2 * half) + 1.0 + (delta - half) / (2 * half)
    return 1.0


def stable_timestep(a, m, E, rho, lattice="sc", c=None):
    """Critical time step for cube edge a, horizon delta = m * a_spacing, Young's modulus E (or c)."""
    volume = a ** 3 / len(BASIS[lattice])
    # PERI's lattice constant (lc) is the cube edge; the horizon is m times the nearest spacing
    spacing = a if lattice == "sc" else a * min(math.sqrt(sum(b * b for b in v)) for v in BASIS[lattice][1:])
    delta = m * spacing
    c = micromodulus(E, delta) if c is None else c
    lengths = family(a, delta, lattice)
    stiffness = sum(volume * c * horizon_scale(r, delta, a) / r for r in lengths)
    return math.sqrt(2.0 * rho / stiffness), len(lengths)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.001, help="cube edge of the lattice [m]")
    ap.add_argument("--m", type=float, default=3.015, help="horizon / nearest spacing")
    ap.add_argument("--E", type=float, default=191e9)
    ap.add_argument("--rho", type=float, default=8000.0)
    ap.add_argument("--c", type=float, default=None, help="micromodulus (overrides --E)")
    ap.add_argument("--lattice", choices=sorted(BASIS), default="sc")
    a = ap.parse_args(argv)
    dt, n = stable_timestep(a.dx, a.m, a.E, a.rho, a.lattice, a.c)
    print(f"dt_crit = {dt:.6e} s  (family of {n} partners)")
