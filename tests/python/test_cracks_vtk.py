"""pericrack.output.vtk: the rectangles of fix peri/precut's own crack file as VTK triangles."""
import pathlib
import re

import numpy as np
import pytest

from pericrack.output import vtk as cracks_vtk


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


def test_impactor_series_follows_the_run(plugin, tmp_path):
    """A short 4 mm Kalthoff-Winkler run with a (gzip) dump every sample: one impactor mesh per
    dump, named by its step; each cylinder's centre (the mid-point of its mesh's extent) where the
    impactor is, independently: the start position from the plate (its top row, the deck's gap and
    half the length) plus the impactor's velocity of tips.txt integrated over the samples."""
    import gzip
    import json
    import os
    import subprocess
    kw = pathlib.Path(__file__).resolve().parents[2] / "examples" / "kalthoff-winkler"
    out = tmp_path / "run"
    dx = 0.004
    subprocess.run(["lmp", "-in", str(kw / "kw.in"), "-var", "dx", str(dx), "-var", "kwdir", str(kw),
                    "-var", "plugin", plugin, "-var", "out", str(out), "-var", "nsample", "12",
                    "-var", "dumpevery", "1", "-var", "gzip", "yes", "-log", "none", "-screen", "none"],
                   check=True, timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
    vtk = tmp_path / "vtk"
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
