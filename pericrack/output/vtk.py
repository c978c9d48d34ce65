"""Crack rectangles (fix peri/precut's `write` file: notches, micro-cracks) and the impactor's
cylinder as legacy VTK triangle meshes, which OVITO (File > Load File, VTK) and ParaView read.

    /usr/bin/python3 -m pericrack vtk RESULT/microcracks.txt -o cracks.vtk
    /usr/bin/python3 -m pericrack vtk --cylinder 0 0.15 0.004 y 0.025 0.1 -o impactor.vtk
    /usr/bin/python3 -m pericrack vtk --impactor RESULT -o RESULT/vtk    # one per dump time

Crack lines: `segment x1 y1 x2 y2 zlo zhi` (a rectangle from (x1, y1) to (x2, y2), extruded from
zlo to zhi) and `plane cx cy cz nx ny nz ux uy uz lu lv` (centre c, normal n, u the direction of
the side lu, v = n x u that of lv); '#' starts a comment. Each rectangle is two triangles with the
cell field crack_id (1-based, the order of the file). The cylinder (centre, axis x|y|z, radius,
length) is a closed mesh of 48 sides.

--impactor RESULT: the impactor at each dump time of a run, impactor.<step>.vtk for every
dump.<step>.lammpstrj(.gz) of the folder (OVITO: load impactor.*.vtk as a file sequence; ParaView
groups the numbered files, and impactor.vtk.series, also written, gives it their physical times).
The centre at each step is the row of that TimeStep in RESULT/impactor.txt, the fix ave/time file
of fix peri/impactor's values 1-3 that the Kalthoff-Winkler deck writes every sample (--table and
--columns for another deck's file); the cylinder is the deck's (axis y, radius 0.025, length 0.1;
--axis, --radius, --length otherwise)."""
import argparse
import json
import math
import pathlib

import numpy as np

from ..analysis.files import dump_files, read_text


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


def read_table(path):
    """A fix ave/time file (one row per output: '# TimeStep name ...' header) as {name: column}."""
    lines = read_text(path).splitlines()
    head = next((l[1:].split() for l in lines if l.startswith("#") and "TimeStep" in l.split()), None)
    if head is None:
        raise ValueError(f"{path}: no '# TimeStep ...' header line (not a fix ave/time file)")
    rows = np.array([l.split() for l in lines if l.strip() and not l.startswith("#")], float)
    return {name: rows[:, k] for k, name in enumerate(head)}


def impactor_series(folder, outdir, axis="y", radius=0.025, length=0.1, table="impactor.txt",
                    columns=("f_imp[1]", "f_imp[2]", "f_imp[3]"), time_column="v_t"):
    """impactor.<step>.vtk at each numbered dump of the result folder, and impactor.vtk.series;
    returns {step: path}."""
    folder, outdir = pathlib.Path(folder), pathlib.Path(outdir)
    steps = dump_files(folder)
    if not steps:
        raise ValueError(f"{folder}: no dump.<step>.lammpstrj(.gz)")
    tab = read_table(folder / table)
    missing = [c for c in ("TimeStep", *columns) if c not in tab]
    if missing:
        raise ValueError(f"{folder / table}: no column {', '.join(missing)} (columns: {' '.join(tab)})")
    outdir.mkdir(parents=True, exist_ok=True)
    row_of = {int(s): k for k, s in enumerate(tab["TimeStep"])}
    written, series = {}, []
    for step in steps:
        if step not in row_of:
            raise ValueError(f"{folder / table}: no row at step {step} of dump {steps[step].name}")
        k = row_of[step]
        center = [tab[c][k] for c in columns]
        pts, tri = cylinder(center, axis, radius, length)
        path = outdir / f"impactor.{step}.vtk"
        write_vtk(path, pts, tri, title=f"pericrack impactor at step {step}")
        written[step] = path
        entry = {"name": path.name}
        if time_column in tab:
            entry["time"] = float(tab[time_column][k])
        series.append(entry)
    (outdir / "impactor.vtk.series").write_text(
        json.dumps({"file-series-version": "1.0", "files": series}, indent=1) + "\n")
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cracks", nargs="?", help="crack file written by fix peri/precut `write`")
    ap.add_argument("--cylinder", nargs=6, metavar=("CX", "CY", "CZ", "AXIS", "R", "L"),
                    help="write a cylinder instead (centre, axis x|y|z, radius, length)")
    ap.add_argument("--impactor", metavar="RESULT",
                    help="write the impactor at each dump time of this result folder instead (-o: a folder)")
    ap.add_argument("--axis", default="y", choices="xyz", help="--impactor: the cylinder's axis (y)")
    ap.add_argument("--radius", type=float, default=0.025, help="--impactor: its radius (0.025)")
    ap.add_argument("--length", type=float, default=0.1, help="--impactor: its length (0.1)")
    ap.add_argument("--table", default="impactor.txt",
                    help="--impactor: fix ave/time file in RESULT with the centre (impactor.txt)")
    ap.add_argument("--columns", nargs=3, default=["f_imp[1]", "f_imp[2]", "f_imp[3]"], metavar="COL",
                    help="--impactor: the table's columns of the centre x y z (f_imp[1] f_imp[2] f_imp[3])")
    ap.add_argument("-o", "--out", required=True, help="VTK file to write (--impactor: folder of the series)")
    a = ap.parse_args(argv)
    if a.impactor:
        written = impactor_series(a.impactor, a.out, a.axis, a.radius, a.length, a.table, tuple(a.columns))
        print(f"{len(written)} files impactor.<step>.vtk and impactor.vtk.series in {a.out}")
        return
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
