#!/usr/bin/env python3
"""Crack rectangles (fix peri/precut's `write` file: notches, micro-cracks) and the impactor's
cylinder as legacy VTK triangle meshes, which OVITO (File > Load File, VTK) and ParaView read.

    /usr/bin/python3 tools/cracks_vtk.py RESULT/microcracks.txt -o cracks.vtk
    /usr/bin/python3 tools/cracks_vtk.py --cylinder 0 0.15 0.004 y 0.025 0.1 -o impactor.vtk

Crack lines: `segment x1 y1 x2 y2 zlo zhi` (a rectangle from (x1, y1) to (x2, y2), extruded from
zlo to zhi) and `plane cx cy cz nx ny nz ux uy uz lu lv` (centre c, normal n, u the direction of
the side lu, v = n x u that of lv); '#' starts a comment. Each rectangle is two triangles with the
cell field crack_id (1-based, the order of the file). The cylinder (centre, axis x|y|z, radius,
length) is a closed mesh of 48 sides; for the impactor at a later time, shift the centre by its
displacement (fix peri/impactor's values 1-3)."""
import argparse
import math

import numpy as np


def rectangles(text):
    """Corner quadruples (4 x 3 arrays) of the cracks of a precut crack file."""
    out = []
    for lineno, line in enumerate(text.splitlines(), 1):
        w = line.split("#")[0].split()
        if not w:
            continue
        v = [float(x) for x in w[1:]]
        if w[0] == "segment" and len(v) == 6:
            x1, y1, x2, y2, zlo, zhi = v
            out.append(np.array([[x1, y1, zlo], [x2, y2, zlo], [x2, y2, zhi], [x1, y1, zhi]]))
        elif w[0] == "plane" and len(v) == 11:
            c, n, u = np.array(v[0:3]), np.array(v[3:6]), np.array(v[6:9])
            n = n / np.linalg.norm(n)
            u = u - (u @ n) * n
            u = u / np.linalg.norm(u)
            vv = np.cross(n, u)
            hu, hv = 0.5 * v[9] * u, 0.5 * v[10] * vv
            out.append(np.array([c - hu - hv, c + hu - hv, c + hu + hv, c - hu + hv]))
        else:
            raise ValueError(f"line {lineno}: not a segment (6 numbers) or plane (11 numbers): {line!r}")
    return out


def cylinder(center, axis, radius, length, sides=48):
    """Points and triangles of a closed cylinder along axis x, y or z."""
    k = "xyz".index(axis)
    a, b = [i for i in range(3) if i != k]
    pts = []
    for end in (-0.5, 0.5):
        for s in range(sides):
            p = np.array(center, float)
            p[k] += end * length
            p[a] += radius * math.cos(2 * math.pi * s / sides)
            p[b] += radius * math.sin(2 * math.pi * s / sides)
            pts.append(p)
    for end in (-0.5, 0.5):
        p = np.array(center, float)
        p[k] += end * length
        pts.append(p)
    tri = []
    c0, c1 = 2 * sides, 2 * sides + 1
    for s in range(sides):
        t = (s + 1) % sides
        tri += [(s, t, sides + t), (s, sides + t, sides + s), (c0, t, s), (c1, sides + s, sides + t)]
    return np.array(pts), tri


def write_vtk(path, pts, tri, cell_ids=None, title="pericrack geometry"):
    with open(path, "w") as fh:
        fh.write(f"# vtk DataFile Version 3.0\n{title}\nASCII\nDATASET POLYDATA\n")
        fh.write(f"POINTS {len(pts)} double\n")
        for p in pts:
            fh.write(f"{p[0]:.17g} {p[1]:.17g} {p[2]:.17g}\n")
        fh.write(f"POLYGONS {len(tri)} {4 * len(tri)}\n")
        for t in tri:
            fh.write(f"3 {t[0]} {t[1]} {t[2]}\n")
        if cell_ids is not None:
            fh.write(f"CELL_DATA {len(tri)}\nSCALARS crack_id int 1\nLOOKUP_TABLE default\n")
            fh.write("\n".join(str(i) for i in cell_ids) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cracks", nargs="?", help="crack file written by fix peri/precut `write`")
    ap.add_argument("--cylinder", nargs=6, metavar=("CX", "CY", "CZ", "AXIS", "R", "L"),
                    help="write a cylinder instead (centre, axis x|y|z, radius, length)")
    ap.add_argument("-o", "--out", required=True, help="VTK file to write")
    a = ap.parse_args(argv)
    if a.cylinder:
        cx, cy, cz, axis, r, length = a.cylinder
        pts, tri = cylinder((float(cx), float(cy), float(cz)), axis, float(r), float(length))
        write_vtk(a.out, pts, tri, title="pericrack impactor")
        return
    if not a.cracks:
        ap.error("give a crack file or --cylinder")
    with open(a.cracks) as fh:
        rects = rectangles(fh.read())
    pts = np.concatenate(rects) if rects else np.zeros((0, 3))
    tri, ids = [], []
    for k in range(len(rects)):
        tri += [(4 * k, 4 * k + 1, 4 * k + 2), (4 * k, 4 * k + 2, 4 * k + 3)]
        ids += [k + 1, k + 1]
    write_vtk(a.out, pts, tri, ids, title=f"pericrack cracks from {a.cracks}")


if __name__ == "__main__":
    main()
