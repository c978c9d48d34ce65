"""A run for ParaView: its particles and crack paths as VTK XML PolyData series (.vtp files and
a .pvd collection holding their physical times); crack rectangles (fix peri/precut's `write`
file: notches, micro-cracks) and the impactor's cylinder as legacy VTK triangle meshes, which
OVITO (File > Load File, VTK) and ParaView read.

    /usr/bin/python3 -m pericrack vtk --run RESULT -o RESULT/vtk      # everything below, one folder
    /usr/bin/python3 -m pericrack vtk RESULT/microcracks.txt -o cracks.vtk
    /usr/bin/python3 -m pericrack vtk --cylinder 0 0.15 0.004 y 0.025 0.1 -o impactor.vtk
    /usr/bin/python3 -m pericrack vtk --impactor RESULT -o RESULT/vtk    # one per dump time

Crack lines: `segment x1 y1 x2 y2 zlo zhi` (a rectangle from (x1, y1) to (x2, y2), extruded from
zlo to zhi) and `plane cx cy cz nx ny nz ux uy uz lu lv` (centre c, normal n, u the direction of
the side lu, v = n x u that of lv); '#' starts a comment. Each rectangle is two triangles with the
cell field crack_id (1-based, the order of the file). The cylinder (centre, axis x|y|z, radius,
length) is a closed mesh of 48 sides.

--run RESULT: for every numbered dump of the run (dump.<step>.lammpstrj(.gz), the decks' `dump
custom ... time yes`), particles.<step>.vtp: the particles as vertices with the point arrays id,
type, damage (c_dmg), run_damage (the dump's f_<precut fix>[2] column: damage without the
micro-cracks' and notches' own cuts; damage itself where the dump has none, as the deck does),
velocity (vx vy vz) and contact_force (the impactor's per-atom force, f_<fix>[1..3]), where the
dump has those columns; crack_paths.<step>.vtp: each crack's main branch (the dump local files
path<side>.<step>.txt of compute crack/tip: x y z arc) as one polyline with the point array arc
and the cell array crack (0 L, 1 R); particles.pvd and crack_paths.pvd, which ParaView opens as
time series with the dumps' times; and the impactor series below. ParaView: File > Open
particles.pvd and crack_paths.pvd (and impactor.vtk.series).

--impactor RESULT: the impactor at each dump time of a run, impactor.<step>.vtk for every
dump.<step>.lammpstrj(.gz) of the folder (OVITO: load impactor.*.vtk as a file sequence; ParaView
groups the numbered files, and impactor.vtk.series, also written, gives it their physical times).
The centre at each step is the row of that TimeStep in RESULT/impactor.txt, the fix ave/time file
of fix peri/impactor's values 1-3 that the Kalthoff-Winkler deck writes every sample (--table and
--columns for another deck's file); the cylinder is the deck's (axis y, radius 0.025, length 0.1;
--axis, --radius, --length otherwise)."""
import argparse
import base64
import json
import math
import pathlib
import re
import xml.sax.saxutils

import numpy as np

from ..analysis.files import dump_files, read_columns, read_dump, read_local

VTK_TYPES = {np.dtype(np.float64): "Float64", np.dtype(np.int64): "Int64", np.dtype(np.int32): "Int32",
             np.dtype(np.uint8): "UInt8"}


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
    names, data = read_columns(path)
    if not names or "TimeStep" not in names:
        raise ValueError(f"{path}: no '# TimeStep ...' header line (not a fix ave/time file)")
    return {name: data[:, k] for k, name in enumerate(names)}


def _data_array(name, values, ncomp=1):
    """One DataArray element, its values inline as base64 (VTK's 'binary' format: a UInt32 byte
    count, then the little-endian values)."""
    a = np.ascontiguousarray(values)
    a = a.astype(a.dtype.newbyteorder("<"), copy=False)
    raw = a.tobytes()
    data = base64.b64encode(np.uint32(len(raw)).astype("<u4").tobytes() + raw).decode()
    return (f'<DataArray type="{VTK_TYPES[a.dtype.newbyteorder("=")]}" Name="{name}" '
            f'NumberOfComponents="{ncomp}" format="binary">{data}</DataArray>')


def write_vtp(path, points, point_data=None, lines=None, cell_data=None):
    """A VTK XML PolyData file: the points (n x 3), as vertices (lines None) or as polylines
    (lines: a list of index arrays, one per line); point_data/cell_data {name: array (n,) or
    (n, 3)}."""
    points = np.asarray(points, float).reshape(-1, 3)
    n = len(points)
    if lines is None:
        cells, offsets = np.arange(n, dtype=np.int64), np.arange(1, n + 1, dtype=np.int64)
        kind, nverts, nlines = "Verts", n, 0
    else:
        cells = np.concatenate([np.asarray(c, np.int64) for c in lines]) if lines else np.zeros(0, np.int64)
        offsets = np.cumsum([len(c) for c in lines]).astype(np.int64)
        kind, nverts, nlines = "Lines", 0, len(lines)

    def arrays(data):
        return "".join(_data_array(k, v, 1 if np.ndim(v) == 1 else np.shape(v)[1]) for k, v in (data or {}).items())
    cell_tag = f"<CellData>{arrays(cell_data)}</CellData>" if cell_data else ""
    body = (f'<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
            f'header_type="UInt32"><PolyData><Piece NumberOfPoints="{n}" NumberOfVerts="{nverts}" '
            f'NumberOfLines="{nlines}" NumberOfStrips="0" NumberOfPolys="0">'
            f"<PointData>{arrays(point_data)}</PointData>{cell_tag}"
            f"<Points>{_data_array('Points', points, 3)}</Points>"
            f"<{kind}>{_data_array('connectivity', cells)}{_data_array('offsets', offsets)}</{kind}>"
            "</Piece></PolyData></VTKFile>\n")
    pathlib.Path(path).write_text(body)
    return path


def write_pvd(path, entries):
    """A ParaView collection (.pvd) of (time, file name) entries: a time series."""
    rows = "".join(f'<DataSet timestep="{t!r}" part="0" file={xml.sax.saxutils.quoteattr(str(f))}/>\n'
                   for t, f in entries)
    pathlib.Path(path).write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                                  f"<Collection>\n{rows}</Collection>\n</VTKFile>\n")
    return path


def _fix_columns(head, pattern):
    return [h for h in head if re.fullmatch(pattern, h)]


def particle_arrays(head, rows):
    """The point arrays of one dump frame (module doc) from its column names and rows."""
    col = {h: k for k, h in enumerate(head)}
    out = {}
    for name, key, dtype in (("id", "id", np.int64), ("type", "type", np.int32), ("damage", "c_dmg", np.float64)):
        if key in col:
            out[name] = rows[:, col[key]].astype(dtype)
    # run damage: a fix's column 2 alone (peri/precut's); a column 2 next to a 1 is a vector's y
    run = [h for h in _fix_columns(head, r"f_\w+\[2\]") if f"{h[:-3]}[1]" not in col]
    if run:
        out["run_damage"] = rows[:, col[run[0]]]
    elif "damage" in out:
        out["run_damage"] = out["damage"].copy()
    if all(k in col for k in ("vx", "vy", "vz")):
        out["velocity"] = rows[:, [col["vx"], col["vy"], col["vz"]]]
    force = [h[:-3] for h in _fix_columns(head, r"f_\w+\[1\]") if f"{h[:-3]}[2]" in col and f"{h[:-3]}[3]" in col]
    if force:
        out["contact_force"] = rows[:, [col[f"{force[0]}[{k}]"] for k in (1, 2, 3)]]
    return out


def crack_path_lines(folder, step, sides="LR"):
    """Points (x y z), the polylines (index arrays, ordered by arc length) and their arrays of the
    crack paths at one dump step (path<side>.<step>.txt)."""
    pts, lines, arc, crack = [], [], [], []
    for k, side in enumerate(sides):
        f = pathlib.Path(folder) / f"path{side}.{step}.txt"
        if not f.exists():
            continue
        e = read_local(f)
        e = e[np.argsort(e[:, 3], kind="stable")]
        if len(e) < 2:
            continue
        lines.append(np.arange(len(e)) + sum(len(p) for p in pts))
        pts.append(e[:, :3])
        arc.append(e[:, 3])
        crack.append(k)
    points = np.concatenate(pts) if pts else np.zeros((0, 3))
    return points, lines, {"arc": np.concatenate(arc) if arc else np.zeros(0)}, {"crack": np.array(crack, np.int32)}


def run_series(folder, outdir):
    """particles.<step>.vtp, crack_paths.<step>.vtp at each numbered dump of the result folder,
    particles.pvd and crack_paths.pvd (module doc); returns {step: time}."""
    folder, outdir = pathlib.Path(folder), pathlib.Path(outdir)
    steps = dump_files(folder)
    if not steps:
        raise ValueError(f"{folder}: no dump.<step>.lammpstrj(.gz)")
    outdir.mkdir(parents=True, exist_ok=True)
    times, parts, paths = {}, [], []
    for step, dump in steps.items():
        head, rows, time = read_dump(dump)
        if time is None:
            raise ValueError(f"{dump}: no ITEM: TIME (the decks' dump_modify ... time yes)")
        col = {h: k for k, h in enumerate(head)}
        name = f"particles.{step}.vtp"
        write_vtp(outdir / name, rows[:, [col["x"], col["y"], col["z"]]], particle_arrays(head, rows))
        parts.append((time, name))
        pts, lines, pdata, cdata = crack_path_lines(folder, step)
        name = f"crack_paths.{step}.vtp"
        write_vtp(outdir / name, pts, pdata, lines=lines, cell_data=cdata)
        paths.append((time, name))
        times[step] = time
    write_pvd(outdir / "particles.pvd", parts)
    write_pvd(outdir / "crack_paths.pvd", paths)
    return times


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
    ap.add_argument("--run", metavar="RESULT",
                    help="write the run's particles, crack paths and impactor as time series (-o: a folder)")
    ap.add_argument("--impactor", metavar="RESULT",
                    help="write the impactor at each dump time of this result folder instead (-o: a folder)")
    ap.add_argument("--axis", default="y", choices="xyz", help="--impactor: the cylinder's axis (y)")
    ap.add_argument("--radius", type=float, default=0.025, help="--impactor: its radius (0.025)")
    ap.add_argument("--length", type=float, default=0.1, help="--impactor: its length (0.1)")
    ap.add_argument("--table", default="impactor.txt",
                    help="--impactor: fix ave/time file in RESULT with the centre (impactor.txt)")
    ap.add_argument("--columns", nargs=3, default=["f_imp[1]", "f_imp[2]", "f_imp[3]"], metavar="COL",
                    help="--impactor: the table's columns of the centre x y z (f_imp[1] f_imp[2] f_imp[3])")
    ap.add_argument("-o", "--out", required=True, help="VTK file to write (--run, --impactor: folder of the series)")
    a = ap.parse_args(argv)
    if a.run:
        times = run_series(a.run, a.out)
        has_imp = (pathlib.Path(a.run) / a.table).exists()
        if has_imp:
            impactor_series(a.run, a.out, a.axis, a.radius, a.length, a.table, tuple(a.columns))
        print(f"{len(times)} frames ({min(times.values()) * 1e6:.2f}-{max(times.values()) * 1e6:.2f} us): "
              f"particles.pvd, crack_paths.pvd{', impactor.vtk.series' if has_imp else ''} in {a.out}")
        return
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
        ap.error("give a crack file, --cylinder, --impactor or --run")
    with open(a.cracks) as fh:
        rects = rectangles(fh.read())
    pts = np.concatenate(rects) if rects else np.zeros((0, 3))
    tri, ids = [], []
    for k in range(len(rects)):
        tri += [(4 * k, 4 * k + 1, 4 * k + 2), (4 * k, 4 * k + 2, 4 * k + 3)]
        ids += [k + 1, k + 1]
    write_vtk(a.out, pts, tri, ids, title=f"pericrack cracks from {a.cracks}")
