"""tools/cracks_vtk.py: the rectangles of fix peri/precut's own crack file as VTK triangles."""
import pathlib
import re
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
import cracks_vtk  # noqa: E402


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
