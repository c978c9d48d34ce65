"""pericrack.analysis.metrics on synthetic series whose metrics are known in closed form."""
import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from pericrack.analysis import metrics as cm

from conftest import PERICRACK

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
    proc = subprocess.run([*PERICRACK, "metrics", str(tmp_path / "s.csv"),
                           "--json", "--plot", str(png)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    assert r["average_speed"] == pytest.approx(V2) and r["edge_time"] == pytest.approx(87e-6)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    bad = subprocess.run([*PERICRACK, "metrics", str(tmp_path / "s.csv"),
                          "--length", "nosuch"], capture_output=True, text=True)
    assert bad.returncode == 2 and "column 'nosuch' not found" in bad.stderr


# ------------------------------------------------------------- the paper's definitions --
# A right notch crack sampled as the paper does (every 4.35 us, 28 samples, 0..117.45 us), seed at
# the notch tip, horizon 3.015 mm, side columns at x = +-100 mm. The tip runs straight along the
# unit vector (0.96, -0.28) (73.74 deg from the notch axis -y) with in-plane distances l_k [mm]
# typed below, then turns at sample 22 to (99, 20) mm. Every expected value is worked out by hand
# from these numbers.
PT = np.arange(28) * 4.35e-6
SEED = (0.0255, 0.0495)
HORIZON = 3.015e-3
SIDE = (-0.1, 0.1)
L_MM = [0, 0, 0, 0, 0, 0, 2, 4, 16, 20, 24, 28, 32, 36, 45, 49, 53, 57, 61, 65, 69, 75]


def _paper_tips(mirror=False):
    l = np.array(L_MM, float) * 1e-3
    tx = list(SEED[0] + 0.96 * l) + [0.099] * 6
    ty = list(SEED[1] - 0.28 * l) + [0.020] * 6
    tx = np.array(tx)
    return (-tx if mirror else tx), np.array(ty)


@pytest.mark.parametrize("mirror", [False, True])
def test_paper_definitions_known_answers(mirror):
    tx, ty = _paper_tips(mirror)
    seed = (-SEED[0], SEED[1]) if mirror else SEED
    r = cm.paper_metrics(PT, tx, ty, seed, HORIZON, SIDE)
    # in-plane distance 2 mm (sample 6) is below the horizon, 4 mm (sample 7) above it
    assert r["initiation_time"] == pytest.approx(30.45e-6)
    # within one horizon of the side: x >= 96.985 mm, i.e. l >= 71.485 / 0.96 = 74.46 mm:
    # sample 20 (69 mm, x = 91.74 mm) is not, sample 21 (75 mm, x = 97.5 mm) is
    assert r["edge_time"] == pytest.approx(91.35e-6)
    assert r["length_at_edge"] == pytest.approx(0.075)
    assert r["average_speed"] == pytest.approx(0.075 / 60.9e-6)              # 1231.5 m/s
    # window 52.2-91.4 us: samples 12 (32 mm) and 21 (75 mm), 39.15 us apart, no interpolation
    assert r["window_samples"] == pytest.approx([52.2e-6, 91.35e-6])
    assert r["window_speed"] == pytest.approx(0.043 / 39.15e-6)              # 1098.3 m/s
    # speeds: 12 mm in the sample before 34.8 us (outside the window), 9 mm before 60.9 us
    assert r["max_speed"] == pytest.approx(0.012 / 4.35e-6)
    assert r["max_speed_time"] == pytest.approx(34.8e-6)
    assert r["max_speed_window"] == pytest.approx(0.009 / 4.35e-6)
    assert r["max_speed_time_window"] == pytest.approx(60.9e-6)
    # angle at min(edge 91.35, 91.4) = sample 21, on the straight part (not the turn at 95.7 us)
    assert r["angle_time"] == pytest.approx(91.35e-6)
    assert r["angle_deg"] == pytest.approx(math.degrees(math.atan2(0.96, 0.28)))   # 73.74


def test_paper_edge_distance_option_and_events_not_reached():
    tx, ty = _paper_tips()
    # 1.5 dx = 1.5 mm: x >= 98.5 mm, first at sample 22 (x = 99 mm, 95.7 us); the in-plane length
    # there is |(99, 20) - (25.5, 49.5)| mm; the angle stays at the last sample <= 91.4 us
    r = cm.paper_metrics(PT, tx, ty, SEED, HORIZON, SIDE, edge_distance=1.5e-3)
    assert r["edge_time"] == pytest.approx(95.7e-6)
    l22 = math.hypot(73.5e-3, 29.5e-3)
    assert r["length_at_edge"] == pytest.approx(l22)
    assert r["average_speed"] == pytest.approx(l22 / (95.7e-6 - 30.45e-6))
    assert r["angle_time"] == pytest.approx(91.35e-6)
    # only up to sample 20 (87.0 us): no edge, no average; the window ends at its last sample;
    # the angle at the last sample, 87.0 us
    r = cm.paper_metrics(PT[:21], tx[:21], ty[:21], SEED, HORIZON, SIDE)
    assert r["edge_time"] is None and r["average_speed"] is None and r["length_at_edge"] is None
    assert r["window_samples"] == pytest.approx([52.2e-6, 87.0e-6])
    assert r["window_speed"] == pytest.approx(0.037 / 34.8e-6)
    assert r["angle_time"] == pytest.approx(87.0e-6)
    # a crack that never starts: no initiation, no angle, no maximum
    r = cm.paper_metrics(PT, np.full(28, SEED[0]), np.full(28, SEED[1]), SEED, HORIZON, SIDE)
    assert r["initiation_time"] is None and r["edge_time"] is None and r["angle_deg"] is None
    assert r["max_speed"] == 0.0 and r["max_speed_time"] is None


def test_crack_angle_takes_the_last_sample_at_or_before():
    tx, ty = _paper_tips()
    straight = math.degrees(math.atan2(0.96, 0.28))
    turned = math.degrees(math.atan2(73.5, 29.5))          # the tip at (99, 20) mm
    assert cm.crack_angle(PT, tx, ty, SEED, 91.4e-6) == (pytest.approx(straight), pytest.approx(91.35e-6))
    assert cm.crack_angle(PT, tx, ty, SEED, 95.7e-6)[0] == pytest.approx(turned)
    assert cm.crack_angle(PT, tx, ty, SEED, -1.0) == (None, None)


def test_driver_angle_at_the_last_sample_at_or_before_91_4us():
    """Before issue 12 the driver took the first sample at or after 91.4 us (95.7 us)."""
    from pericrack import cli as drv
    tx, ty = _paper_tips()
    l3 = np.hypot(tx - SEED[0], ty - SEED[1])
    series = {"time": list(PT), "imp_vy": [-20.0] * 28}
    for f, v in (("tx", tx), ("ty", ty), ("length", l3), ("speed", np.zeros(28)),
                 ("tinit", np.full(28, -1.0)), ("tedge", np.full(28, -1.0))):
        series[f"R_{f}"] = list(v)
    m = drv.crack_metrics_of(series, "R", SEED, horizon=HORIZON, plate_x=SIDE)
    assert m["angle_deg"] == pytest.approx(math.degrees(math.atan2(0.96, 0.28)))
    assert m["outward"] is True
    assert m["pd_initiation_us"] == pytest.approx(30.45) and m["pd_edge_us"] == pytest.approx(91.35)
    assert m["pd_avg_speed"] == pytest.approx(0.075 / 60.9e-6)
    assert m["pd_t_max_speed_window_us"] == pytest.approx(60.9) and m["pd_t_max_speed_us"] == pytest.approx(34.8)


def test_cli_both_definitions_from_a_tips_file(tmp_path):
    """A fix ave/time file as the deck writes (tips.txt: time, then compute tipR's 9 values)."""
    tx, ty = _paper_tips()
    l3 = np.hypot(tx - SEED[0], ty - SEED[1])
    with open(tmp_path / "tips.txt", "w") as fh:
        fh.write("# Time-averaged data for fix tips\n# TimeStep v_t " +
                 " ".join(f"c_tipR[{k}]" for k in range(1, 10)) + "\n")
        for k in range(28):
            fh.write(f"{50 * k} {PT[k]!r} {tx[k]!r} {ty[k]!r} 0.004 {l3[k]!r} {l3[k]!r} 0 0 -1 -1\n")
    proc = subprocess.run([*PERICRACK, "metrics", str(tmp_path / "tips.txt"),
                           "--tip", "tipR", "--horizon", "3.015e-3", "--side", "-0.1", "0.1", "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    assert r["paper"]["initiation_time"] == pytest.approx(30.45e-6)
    assert r["paper"]["average_speed"] == pytest.approx(0.075 / 60.9e-6)
    assert r["initiation_time"] == pytest.approx(30.45e-6)       # project: 3-D length > --horizon
    txt = subprocess.run([*PERICRACK, "metrics", str(tmp_path / "tips.txt"),
                          "--tip", "tipR", "--horizon", "3.015e-3", "--side", "-0.1", "0.1"],
                         capture_output=True, text=True).stdout
    assert "paper definition" in txt and "1231.53" in txt


def test_paper_maximum_speed_ties_are_listed():
    """Two samples with the same in-plane step (9 mm at 60.9 and 69.6 us): the first is the time
    of the maximum, both are listed."""
    l = list(L_MM)
    l[16] = l[15] + 9          # sample 16 (69.6 us): 9 mm too; later samples move by 4 mm again
    for k in range(17, 22):
        l[k] = l[k - 1] + (4 if k < 21 else 2)
    tx = SEED[0] + 0.96 * np.array(l) * 1e-3
    ty = SEED[1] - 0.28 * np.array(l) * 1e-3
    r = cm.paper_metrics(PT[:22], tx, ty, SEED, HORIZON, SIDE)
    assert r["max_speed_time_window"] == pytest.approx(60.9e-6)
    assert r["max_speed_times_window"] == pytest.approx([60.9e-6, 69.6e-6])
    assert r["max_speed_times"] == pytest.approx([34.8e-6])


def _band_plate(angle_deg, side, half_width=1.6e-3, length=60e-3):
    """A 1 mm lattice of the Kalthoff-Winkler plate (3 layers) with a damaged band from the seed at
    angle_deg from -y toward side, damage 0.45 in the band; distractors: a fully damaged blob on
    the other side of the seed, a damaged strip above the seed (the slot faces) and weak damage
    (0.1) everywhere else."""
    g = np.arange(-100, 101) * 1e-3, np.arange(0, 101) * 1e-3, np.array([0.0, 1e-3, 2e-3])
    x0 = np.stack(np.meshgrid(*g, indexing="ij"), axis=-1).reshape(-1, 3)
    seed = (side * 25.5e-3, 49.5e-3)
    a = math.radians(angle_deg)
    u = np.array([side * math.sin(a), -math.cos(a)])
    r = x0[:, :2] - seed
    along, across = r @ u, r @ np.array([-u[1], u[0]])
    dmg = np.full(len(x0), 0.1)
    dmg[(along > 0) & (along < length) & (abs(across) <= half_width)] = 0.45
    dmg[np.hypot(r[:, 0] + side * 20e-3, r[:, 1] + 20e-3) < 6e-3] = 1.0      # other side of the seed
    dmg[(abs(r[:, 0] - side * 1.5e-3) < 1e-3) & (r[:, 1] > 0)] = 0.8          # above the seed
    return x0, dmg, seed


@pytest.mark.parametrize("angle,side", [(68.0, 1), (68.0, -1), (60.0, 1), (75.0, -1)])
def test_band_angle_recovers_the_band_and_ignores_the_rest(angle, side):
    """The total-least-squares line of a damaged band at a known angle, with damage elsewhere
    (other side of the seed, above it, below the threshold) that must not count."""
    x0, dmg, seed = _band_plate(angle, side)
    got, n = cm.band_angle(x0, dmg, seed, side)
    assert got == pytest.approx(angle, abs=0.5)
    assert n > 3 * 60 * 3          # the band's particles, all 3 layers
    # the distractors do count when the threshold admits the weak damage: the estimate moves
    worse, _ = cm.band_angle(x0, dmg, seed, side, d_min=0.05)
    assert abs(worse - angle) > 2.0


def test_band_angle_without_a_band():
    x0, dmg, seed = _band_plate(68.0, 1)
    assert cm.band_angle(x0, np.zeros(len(x0)), seed, 1) == (None, 0)
