"""tools/crack_metrics.py on synthetic series whose metrics are known in closed form."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
import crack_metrics as cm  # noqa: E402

DT = 0.5e-6
T = np.arange(0, 241) * DT                      # 0 .. 120 us
T_START, T_KINK, V1, V2 = 20e-6, 40e-6, 1000.0, 1500.0
L_EDGE = 0.09                                   # reached at 40 us + 0.07 m / 1500 m/s = 86.67 us


def length(t):
    return np.where(t < T_START, 0.0, np.where(t < T_KINK, V1 * (t - T_START),
                                               V1 * (T_KINK - T_START) + V2 * (t - T_KINK)))


L = length(T)
SPEED = np.where(T < T_START, 0.0, np.where(T < T_KINK, V1, V2))
SPEED[np.argmin(abs(T - 70e-6))] = 2500.0        # one spike: the time of the maximum speed
T_EDGE_TRUE = T_KINK + (L_EDGE - V1 * (T_KINK - T_START)) / V2
# as compute crack/tip reports it: -1, then the first sample time at or after the event
TEDGE = np.where(L >= L_EDGE, T[np.argmax(L >= L_EDGE)], -1.0)


def test_metrics_known_answers():
    r = cm.metrics(T, L, SPEED, tedge=TEDGE)
    assert r["initiation_time"] == pytest.approx(T_START + DT)      # first sample with L > 0
    assert r["edge_time"] == pytest.approx(87e-6)                   # first sample after 86.67 us
    assert r["average_speed"] == pytest.approx(V2, rel=1e-9)        # the window lies in phase 2
    assert r["max_speed"] == 2500.0 and r["max_speed_time"] == pytest.approx(70e-6)
    assert r["window"] == [52.2e-6, 91.4e-6]


def test_thresholds_and_window_options():
    r = cm.metrics(T, L, init_length=0.01, edge_length=L_EDGE, window=(25e-6, 35e-6))
    assert r["initiation_time"] == pytest.approx(30.5e-6)          # L(30 us) = 0.01 is not above
    assert r["edge_time"] == pytest.approx(87e-6)
    assert T_EDGE_TRUE < r["edge_time"] <= T_EDGE_TRUE + DT
    assert r["average_speed"] == pytest.approx(V1, rel=1e-9)
    # a window across the kink averages the two speeds by time
    r = cm.metrics(T, L, window=(30e-6, 50e-6))
    assert r["average_speed"] == pytest.approx(0.5 * (V1 + V2), rel=1e-9)
    # without a speed column, backward differences: max speed is V2, first reached right after the kink
    assert r["max_speed"] == pytest.approx(V2) and r["max_speed_time"] == pytest.approx(T_KINK + DT)
    # events that never happen, a window the series does not cover
    r = cm.metrics(T, L, init_length=1.0, edge_length=1.0, window=(100e-6, 200e-6))
    assert r["initiation_time"] is None and r["edge_time"] is None and r["average_speed"] is None


def test_path_column_is_preferred_for_the_average():
    path = 2.0 * L      # a tip that zigzags: path longer than the straight length
    r = cm.metrics(T, L, path=path)
    assert r["average_speed"] == pytest.approx(2 * V2, rel=1e-9)


def _write_csv(p):
    with open(p, "w") as fh:
        fh.write("time,length,speed,tedge\n")
        for row in zip(T, L, SPEED, TEDGE):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")


def test_load_csv_ave_time_and_print(tmp_path):
    _write_csv(tmp_path / "s.csv")
    s = cm.load_series(tmp_path / "s.csv")
    assert np.allclose(s["time"], T) and np.allclose(s["length"], L) and np.allclose(s["tedge"], TEDGE)
    # fix ave/time: named columns, steps and no time column -> time = step * dt
    with open(tmp_path / "ave.txt", "w") as fh:
        fh.write("# Time-averaged data for fix ave\n# TimeStep c_tip[4] c_tip[5] c_tip[6] c_tip[9]\n")
        for k, row in enumerate(zip(L, L, SPEED, TEDGE)):
            fh.write(f"{5 * k} " + " ".join(repr(float(v)) for v in row) + "\n")
    s = cm.load_series(tmp_path / "ave.txt", dt=DT / 5)
    assert np.allclose(s["time"], T) and np.allclose(s["path"], L) and np.allclose(s["speed"], SPEED)
    with pytest.raises(ValueError, match="no time column"):
        cm.load_series(tmp_path / "ave.txt")
    # fix print: no header, names given
    with open(tmp_path / "print.txt", "w") as fh:
        fh.write("# Fix print output for fix pr\n")
        for row in zip(T, L, SPEED):
            fh.write(" ".join(repr(float(v)) for v in row) + "\n")
    s = cm.load_series(tmp_path / "print.txt", columns=["time", "length", "speed"])
    assert cm.metrics(s["time"], s["length"], s["speed"])["max_speed_time"] == pytest.approx(70e-6)
    with pytest.raises(ValueError, match="3 columns but 2 names"):
        cm.load_series(tmp_path / "print.txt", columns=["time", "length"])


def test_cli_json_and_plot(tmp_path):
    _write_csv(tmp_path / "s.csv")
    png = tmp_path / "crack.png"
    proc = subprocess.run([sys.executable, str(ROOT / "tools" / "crack_metrics.py"), str(tmp_path / "s.csv"),
                           "--json", "--plot", str(png)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    assert r["average_speed"] == pytest.approx(V2) and r["edge_time"] == pytest.approx(87e-6)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    bad = subprocess.run([sys.executable, str(ROOT / "tools" / "crack_metrics.py"), str(tmp_path / "s.csv"),
                          "--length", "nosuch"], capture_output=True, text=True)
    assert bad.returncode == 2 and "column 'nosuch' not found" in bad.stderr
