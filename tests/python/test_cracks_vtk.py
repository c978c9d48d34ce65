"""pericrack.output.vtk: the rectangles of fix peri/precut's own crack file as VTK triangles, the
impactor series, and a run's particles and crack paths as .vtp series for ParaView."""
import re
import subprocess

import numpy as np
import pytest

from pericrack.output import vtk as cracks_vtk
from pericrack.run.lammps import child_env, lmp_command

from conftest import PLUGIN, ROOT


def read_vtk(path):
    t = path.read_text()
    n = int(re.search(r"POINTS (\d+)", t).group(1))
    body = t.split("double\n", 1)[1].splitlines()
    pts = np.array([list(map(float, l.split())) for l in body[:n]])
    ntri = int(re.search(r"POLYGONS (\d+)", t).group(1))
    i = body.index(next(l for l in body if l.startswith("POLYGONS")))
    tri = [list(map(int, l.split()))[1:] for l in body[i + 1:i + 1 + ntri]]
    return pts, tri


def test_the_fixs_own_file_round_trips(lmp, plugin, tmp_path):
    from peri_setup import block
    f = tmp_path / "cracks.txt"
    lmp.commands_string(block(10, 8, 3, 0.002, plugin=plugin) +
                        f"fix c all peri/precut units box segment 0.004 0.003 0.012 0.009 -0.001 0.005 "
                        f"plane 0.01 0.01 0.002 0 0 2 3 0 0 0.004 0.006 write {f}\n")
    out = tmp_path / "c.vtk"
    cracks_vtk.main([str(f), "-o", str(out)])
    pts, tri = read_vtk(out)
    assert len(pts) == 8 and len(tri) == 4
    # the segment: corners at its ends and z extent
    np.testing.assert_allclose(pts[:4], [[0.004, 0.003, -0.001], [0.012, 0.009, -0.001],
                                         [0.012, 0.009, 0.005], [0.004, 0.003, 0.005]], atol=1e-15)
    # the plane: normal z, u = x (length 0.004), v = z x x = y (0.006), centred at (0.01, 0.01)
    np.testing.assert_allclose(pts[4:], [[0.008, 0.007, 0.002], [0.012, 0.007, 0.002],
                                         [0.012, 0.013, 0.002], [0.008, 0.013, 0.002]], atol=1e-15)
    # the triangles cover each rectangle once: area of the plane's two = 0.004 x 0.006
    area = sum(0.5 * np.linalg.norm(np.cross(pts[b] - pts[a], pts[c] - pts[a])) for a, b, c in tri[2:])
    assert abs(area - 0.004 * 0.006) < 1e-18


def test_cylinder_is_closed_with_the_right_volume(tmp_path):
    out = tmp_path / "imp.vtk"
    cracks_vtk.main(["--cylinder", "0", "0.15", "0.004", "y", "0.025", "0.1", "-o", str(out)])
    pts, tri = read_vtk(out)
    # divergence theorem: volume of the closed mesh; a 48-gon prism of radius 25 mm, length 100 mm
    vol = sum(np.dot(pts[a], np.cross(pts[b], pts[c])) for a, b, c in tri) / 6.0
    expect = 0.5 * 48 * 0.025 ** 2 * np.sin(2 * np.pi / 48) * 0.1
    assert abs(abs(vol) - expect) < 1e-12
    assert pts[:, 1].min() == np.float64(0.15 - 0.05)


DX = 0.004


@pytest.fixture(scope="module")
def kw_run(tmp_path_factory):
    """A short 4 mm Kalthoff-Winkler run with a (gzip) dump every sample (12 samples, 52.2 us:
    the right crack has a path from the 9th on)."""
    out = tmp_path_factory.mktemp("kw") / "run"
    kw = ROOT / "examples" / "kalthoff-winkler"
    subprocess.run(lmp_command(["-in", kw / "kw.in", "-var", "dx", DX, "-var", "kwdir", kw, "-var", "plugin", PLUGIN,
                                "-var", "out", out, "-var", "nsample", 12, "-var", "dumpevery", 1,
                                "-var", "gzip", "yes", "-log", "none", "-screen", "none"]),
                   check=True, timeout=300, env=child_env())
    return out


def test_impactor_series_follows_the_run(kw_run, tmp_path):
    """A short 4 mm Kalthoff-Winkler run with a (gzip) dump every sample: one impactor mesh per
    dump, named by its step; each cylinder's centre (the mid-point of its mesh's extent) where the
    impactor is, independently: the start position from the plate (its top row, the deck's gap and
    half the length) plus the impactor's velocity of tips.txt integrated over the samples."""
    import gzip
    import json
    out, vtk, dx = kw_run, tmp_path / "vtk", DX
    cracks_vtk.main(["--impactor", str(out), "-o", str(vtk)])
    dumps = {int(p.name.split(".")[1]): p for p in out.glob("dump.*.lammpstrj.gz") if p.name.split(".")[1].isdigit()}
    assert len(dumps) == 13                                  # samples 0..12
    assert sorted(int(p.name.split(".")[1]) for p in vtk.glob("impactor.*.vtk")) == sorted(dumps)

    def frame(step):
        lines = gzip.open(dumps[step], "rt").read().splitlines()
        i = lines.index("ITEM: ATOMS id type x y z vx vy vz c_dmg f_notch[2] f_imp[1] f_imp[2] f_imp[3]")
        return float(lines[3]), np.array([l.split() for l in lines[i + 1:]], float)
    _, a0 = frame(0)
    y_start = a0[:, 3].max() + 0.01 * dx + 0.05              # the deck: top row + gap + half length
    z_mid = 0.5 * (a0[:, 4].min() + a0[:, 4].max())
    lines = (out / "tips.txt").read_text().splitlines()
    head = lines[1].lstrip("# ").split()
    tips = np.array([l.split() for l in lines[2:] if l.strip()], float)
    t, vy = tips[:, head.index("v_t")], tips[:, head.index("f_imp[5]")]
    y_int = y_start + np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * np.diff(t))])
    step_row = {int(s): k for k, s in enumerate(tips[:, 0])}
    series = json.loads((vtk / "impactor.vtk.series").read_text())["files"]
    assert [f["name"] for f in series] == [f"impactor.{s}.vtk" for s in sorted(dumps)]
    moved = []
    for f in series:
        step = int(f["name"].split(".")[1])
        time, _ = frame(step)
        assert f["time"] == pytest.approx(time, rel=1e-12, abs=1e-18)
        pts, _ = read_vtk(vtk / f["name"])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = 0.5 * (lo + hi)
        assert hi[1] - lo[1] == pytest.approx(0.1, rel=1e-12)    # length along y
        assert hi[0] - lo[0] == pytest.approx(0.05, rel=1e-12)   # diameter
        assert abs(centre[0]) < 1e-9 and centre[2] == pytest.approx(z_mid, abs=1e-12)
        # the sampled velocity integrated by the trapezoid rule: 2.4 um off after 12 samples (it
        # drifts about 0.2 um per sample: the time integration's half-step velocities are not the
        # sampled ones), where one sample of lag would be 32 m/s x 4.35 us = 139 um
        assert abs(centre[1] - y_int[step_row[step]]) < 1e-5, (step, centre[1], y_int[step_row[step]])
        moved.append(y_start - centre[1])
    assert moved[0] == pytest.approx(0.0, abs=1e-12) and moved[-1] > 32 * 12 * 4.35e-6 * 0.7


def frame_of(dump):
    """An independent read of one gzip dump frame: its time, column names and rows."""
    import gzip
    lines = gzip.open(dump, "rt").read().splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    return float(lines[lines.index("ITEM: TIME") + 1]), lines[i].split()[2:], np.array([l.split() for l in lines[i + 1:]], float)


def vtp_arrays(path):
    """The arrays of a .vtp file by XML and base64 alone (no VTK): {name: array}, its Piece."""
    import base64
    import xml.etree.ElementTree as ET
    types = {"Float64": "<f8", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1"}
    root = ET.parse(path).getroot()
    assert root.get("type") == "PolyData" and root.get("byte_order") == "LittleEndian"
    piece = root.find("PolyData/Piece")
    out = {}
    for parent in ("PointData", "CellData", "Points", "Verts", "Lines"):
        for da in piece.findall(f"{parent}/DataArray"):
            raw = base64.b64decode(da.text)
            n = int(np.frombuffer(raw[:4], "<u4")[0])
            a = np.frombuffer(raw[4:], types[da.get("type")])
            assert len(raw) == 4 + n == 4 + a.nbytes
            k = int(da.get("NumberOfComponents"))
            out[f"{parent}/{da.get('Name')}"] = a.reshape(-1, k) if k > 1 else a
    return out, piece


def pvd_entries(path):
    import xml.etree.ElementTree as ET
    return [(float(d.get("timestep")), d.get("file")) for d in ET.parse(path).getroot().iter("DataSet")]


def test_run_series_holds_the_dumps_particles_and_paths(kw_run, tmp_path):
    """--run: one particles.<step>.vtp per dump with the dump's own values, the crack paths as
    polylines, both .pvd series at the dumps' physical times (read here without ParaView)."""
    out = tmp_path / "vtk"
    cracks_vtk.main(["--run", str(kw_run), "-o", str(out)])
    dumps = sorted((int(p.name.split(".")[1]), p) for p in kw_run.glob("dump.*.lammpstrj.gz")
                   if p.name.split(".")[1].isdigit())
    parts, paths = pvd_entries(out / "particles.pvd"), pvd_entries(out / "crack_paths.pvd")
    assert [f for _, f in parts] == [f"particles.{s}.vtp" for s, _ in dumps]
    assert [f for _, f in paths] == [f"crack_paths.{s}.vtp" for s, _ in dumps]
    assert (out / "impactor.vtk.series").exists()
    cracked = touched = 0
    for (step, dump), (t, name), (t2, _) in zip(dumps, parts, paths):
        time, head, rows = frame_of(dump)
        assert t == time == t2
        a, piece = vtp_arrays(out / name)
        col = {h: k for k, h in enumerate(head)}
        assert int(piece.get("NumberOfPoints")) == int(piece.get("NumberOfVerts")) == len(rows)
        assert np.array_equal(a["Points/Points"], rows[:, [col["x"], col["y"], col["z"]]])
        assert np.array_equal(a["Verts/connectivity"], np.arange(len(rows)))
        assert np.array_equal(a["PointData/id"], rows[:, col["id"]].astype(int))
        assert np.array_equal(a["PointData/type"], rows[:, col["type"]].astype(int))
        assert np.array_equal(a["PointData/damage"], rows[:, col["c_dmg"]])
        assert np.array_equal(a["PointData/run_damage"], rows[:, col["f_notch[2]"]])
        assert np.array_equal(a["PointData/velocity"], rows[:, [col["vx"], col["vy"], col["vz"]]])
        assert np.array_equal(a["PointData/contact_force"], rows[:, [col[f"f_imp[{k}]"] for k in (1, 2, 3)]])
        touched += bool(np.any(a["PointData/contact_force"] != 0))
        # the crack paths: the local dump's entries, by arc length, one polyline per crack
        p, piece = vtp_arrays(out / f"crack_paths.{step}.vtp")
        want = []
        for side in "LR":
            body = (kw_run / f"path{side}.{step}.txt").read_text().split("ITEM: ENTRIES")[1].splitlines()[1:]
            e = np.array([l.split() for l in body if l.strip()], float).reshape(-1, 4)
            if len(e) >= 2:
                want.append((side, e[np.argsort(e[:, 3])]))
        assert int(piece.get("NumberOfLines")) == len(want) and int(piece.get("NumberOfVerts")) == 0
        if want:
            assert list(p["CellData/crack"]) == ["LR".index(s) for s, _ in want]
            ends = np.cumsum([len(e) for _, e in want])
            assert np.array_equal(p["Lines/offsets"], ends)
            assert np.array_equal(p["Lines/connectivity"], np.arange(ends[-1]))
            allp = np.concatenate([e for _, e in want])
            assert np.array_equal(p["Points/Points"], allp[:, :3]) and np.array_equal(p["PointData/arc"], allp[:, 3])
            cracked += 1
    # the run is one that shows something: the impactor touches, a crack runs
    assert touched >= 10 and cracked >= 3


def test_paraview_loads_the_run(kw_run, tmp_path):
    """ParaView's own readers (pvpython of Debian's python3-paraview) open the series: the times,
    the particle arrays, the crack polylines."""
    import json
    import shutil
    pvpython = shutil.which("pvpython")
    if pvpython is None:
        pytest.skip("no pvpython (Debian's python3-paraview is not installed)")
    out = tmp_path / "vtk"
    cracks_vtk.main(["--run", str(kw_run), "-o", str(out)])
    script = tmp_path / "load.py"
    script.write_text(f"""import json
from paraview import servermanager
from paraview.simple import PVDReader, UpdatePipeline
res = {{}}
for name in ("particles", "crack_paths"):
    r = PVDReader(FileName={str(out)!r} + "/" + name + ".pvd")
    times = list(r.TimestepValues)
    UpdatePipeline(time=times[-1], proxy=r)
    d = servermanager.Fetch(r)
    if d.IsA("vtkMultiBlockDataSet"):
        d = d.GetBlock(0)
    pd = d.GetPointData()
    res[name] = {{"times": times, "points": d.GetNumberOfPoints(), "lines": d.GetNumberOfLines(),
                 "arrays": {{pd.GetArrayName(k): pd.GetArray(k).GetNumberOfComponents() for k in range(pd.GetNumberOfArrays())}},
                 "damage_max": pd.GetArray("damage").GetRange()[1] if pd.GetArray("damage") else None}}
print("RESULT", json.dumps(res))
""")
    r = subprocess.run([pvpython, str(script)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    res = json.loads(r.stdout.split("RESULT", 1)[1])
    times = [t for t, _ in pvd_entries(out / "particles.pvd")]
    last, head, rows = frame_of(sorted(kw_run.glob("dump.108.lammpstrj.gz"))[0])
    assert res["particles"]["times"] == pytest.approx(times) and times[-1] == last
    assert res["particles"]["points"] == len(rows)
    assert res["particles"]["arrays"] == {"id": 1, "type": 1, "damage": 1, "run_damage": 1, "velocity": 3,
                                          "contact_force": 3}
    assert res["particles"]["damage_max"] == pytest.approx(rows[:, head.index("c_dmg")].max())
    assert res["crack_paths"]["times"] == pytest.approx(times)
    assert res["crack_paths"]["lines"] >= 1 and res["crack_paths"]["arrays"] == {"arc": 1}
