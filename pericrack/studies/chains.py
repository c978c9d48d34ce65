"""Do micro-cracks chain for compute crack/tip? Sets the Kalthoff-Winkler deck up (no step run)
with a micro-crack population, takes the particles cracked by the cuts alone (damage/atom above
the compute's threshold 0.3), links those closer than the compute's link (1.5 dx) and counts the
clusters that hold more than one micro-crack (each cracked particle belongs to its nearest
segment). Needs python3-scipy.

    /usr/bin/python3 -m pericrack study chains --dx 0.001 --gap 0.0025 --length 0.005 --mult 1.25 --seed 1
"""
import argparse
import pathlib
import tempfile

import numpy as np

from ..cases.kw import KWDIR as KW
from ..run.lammps import PLUGIN


def chains(dx, gap, length, area="A0", mult=1.0, zscale=1, seed=1, plugin=None, threshold=0.3):
    import lammps
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree
    plugin = plugin or str(PLUGIN)
    with tempfile.TemporaryDirectory() as out:
        v = dict(dx=dx, out=out, kwdir=KW, plugin=plugin, norun=1, mc="random", mcgap=gap, mclen=length,
                 area=area, mult=mult, zscale=zscale, seed=seed)
        args = ["-log", "none", "-screen", "none", "-nocite"]
        for k, val in v.items():
            args += ["-var", k, str(val)]
        lmp = lammps.lammps(cmdargs=args)
        lmp.file(str(KW / "kw.in"))
        lmp.command("run 0 post no")
        n = lmp.get_natoms()
        x0 = np.array(lmp.gather_atoms("x", 1, 3)).reshape(n, 3)    # nothing has moved yet
        d = np.array(lmp.gather("c_dmg", 1, 1)).ravel()
        lmp.close()
        segs = np.array([list(map(float, l.split()[1:5])) for l in
                         (pathlib.Path(out) / "microcracks.txt").read_text().splitlines() if l.startswith("segment")])
    c = x0[d > threshold]
    a, b = segs[:, None, :2], segs[:, None, 2:4]
    ab = b - a
    t = np.clip(np.sum((c[None, :, :2] - a) * ab, -1) / np.sum(ab * ab, -1), 0, 1)
    dist = np.linalg.norm(c[None, :, :2] - (a + t[..., None] * ab), axis=-1)
    owner = np.argmin(dist, 0)
    pairs = cKDTree(c).query_pairs(1.5 * dx, output_type="ndarray")
    g = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(c), len(c)))
    ncomp, lab = connected_components(g, directed=False)
    multi = sum(1 for k in range(ncomp) if len(set(owner[lab == k])) > 1)
    return {"cracks": len(segs), "clusters": int(ncomp), "chained_clusters": int(multi),
            "max_cracked_distance": float(dist.min(0).max())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dx", type=float, default=0.001)
    ap.add_argument("--gap", type=float, required=True, help="least distance between micro-cracks [m]")
    ap.add_argument("--length", type=float, default=0.005, help="micro-crack length [m]")
    ap.add_argument("--area", default="A0")
    ap.add_argument("--mult", type=float, default=1.0)
    ap.add_argument("--zscale", type=float, default=1)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    print(chains(a.dx, a.gap, a.length, a.area, a.mult, a.zscale, a.seed))
    return 0
