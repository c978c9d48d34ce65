"""pericrack.studies.accuracy and pericrack.analysis.tip_lengths on synthetic results whose answers are known:
a straight crack along +x from the notch tip at a given speed, sampled every 4.35 us."""
import json
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from pericrack.studies import accuracy as acc

from conftest import PERICRACK

SAMPLE = 4.35e-6
T = np.arange(28) * SAMPLE
SEED = (0.0255, 0.0495)
XS = 0.1                                   # the side columns at +-100 mm


def fake_result(folder, dx, t_init, speed, wall, horizon_ratio=3.015, dt=None):
    """A finished driver result: the right tip starts at t_init and runs along +x at `speed`
    (reaching x = 100 mm), the left tip mirrors it; the compute's own values follow the same path."""
    x = SEED[0] + np.clip(speed * (T - t_init), 0.0, XS - SEED[0])
    series = {"time": T.tolist(), "imp_y": [0.15] * 28, "imp_vy": [-14.0] * 28, "imp_fy": [0.0] * 28,
              "contacts": [0] * 28}
    for side, sgn in (("R", 1), ("L", -1)):
        tx = sgn * x
        length = np.abs(x - SEED[0])
        sp = np.r_[0.0, np.diff(length) / SAMPLE]
        delta = horizon_ratio * dx
        ti = T[np.argmax(length > delta)] if (length > delta).any() else -1.0
        te = T[np.argmax(x >= XS - 1.5 * dx)] if (x >= XS - 1.5 * dx).any() else -1.0
        for k, v in (("tx", tx), ("ty", [SEED[1]] * 28), ("tz", [0.004] * 28), ("length", length),
                     ("path", length), ("speed", sp), ("n", [0] * 28),
                     ("tinit", np.where(T >= ti, ti, -1.0) if ti >= 0 else [-1.0] * 28),
                     ("tedge", np.where(T >= te, te, -1.0) if te >= 0 else [-1.0] * 28)):
            series[f"{side}_{k}"] = list(map(float, v))
    r = {"status": "ok", "params": {"dx": dx, "vars": {"horizon_ratio": str(horizon_ratio)}},
         "natoms": 1000, "dt": dt or 8.7e-8 * dx / 1e-3, "nranks": 2, "wall_s": wall,
         "peak_rss_mb_per_rank": 100.0, "seeds": {"R": list(SEED), "L": [-SEED[0], SEED[1]]},
         "horizon": horizon_ratio * dx, "plate_x": [-XS, XS], "series": series}
    d = pathlib.Path(folder) / "reference"
    d.mkdir(parents=True)
    (d / "result.json").write_text(json.dumps(r))
    names = ["TimeStep", "v_t"] + [f"c_tip{s}[{k}]" for s in "LR" for k in range(1, 10)] + \
        ["f_imp[2]", "f_imp[5]", "f_imp[8]"]
    rows = [[k * 50, T[k]] + [series[f"{s}_{f}"][k] for s in "LR" for f in
                              ("tx", "ty", "tz", "length", "path", "speed", "n", "tinit", "tedge")] + [0.15, -14.0, 0.0]
            for k in range(28)]
    (d / "tips.csv").write_text(",".join(names) + "\n" + "".join(",".join(map(str, r_)) + "\n" for r_ in rows))
    return folder


@pytest.fixture
def levels(tmp_path):
    # 1 mm: initiation (l > 3.015 mm) at 30.45 us; 2 mm: one sample later start, 10 % slower
    return [fake_result(tmp_path / "dx0.002", 0.002, 26.1e-6 + SAMPLE, 1080.0, 10.0),
            fake_result(tmp_path / "dx0.001", 0.001, 26.1e-6, 1200.0, 100.0),
            fake_result(tmp_path / "dx0.00075", 0.00075, 26.1e-6, 1210.0, 400.0)]


def test_rows_metrics_and_agreement(levels):
    rows = acc.load(levels, "dx", fixed=3.015e-3)
    assert [r["dx"] for r in rows] == [0.002, 0.001, 0.00075]        # finest last
    r1 = rows[1]
    # in-plane length 1200 m/s x (t - 26.1 us) passes 3.015 mm in the sample at 30.45 us
    assert r1["pd_initiation_us"] == pytest.approx(30.45)
    assert r1["fx_initiation_us"] == pytest.approx(30.45)
    # the 2 mm level's own horizon (6.03 mm) is passed later than the fixed 3.015 mm
    assert rows[0]["pd_initiation_us"] > rows[0]["fx_initiation_us"]
    assert acc.agrees(rows[2], rows[1], acc.DEFS["paper"][1])         # 1 % faster, same samples
    assert not acc.agrees(rows[0], rows[1], acc.DEFS["paper"][1])     # 10 % slower
    md = acc.table(rows, "paper", "dx", agree_with=0.001)
    assert "No level coarser than 1 mm agrees with it" in md
    assert "| 0.75 |" in md and md.count("(itself)") == 1


def test_first_agreeing_level_and_saving(tmp_path):
    lv = [fake_result(tmp_path / "a", 0.002, 26.1e-6, 1195.0, 10.0),
          fake_result(tmp_path / "b", 0.001, 26.1e-6, 1200.0, 100.0),
          fake_result(tmp_path / "c", 0.00075, 26.1e-6, 1210.0, 400.0)]
    rows = acc.load(lv, fixed=3.015e-3)
    # the paper's thresholds move with the horizon: 2 mm passes its 6.03 mm a sample later and its
    # average speed init-edge comes out 8 % higher, so only the fixed thresholds agree
    assert "No level coarser than 1 mm agrees" in acc.table(rows, "paper", "dx", agree_with=0.001)
    md = acc.table(rows, "fixed", "dx", agree_with=0.001)
    assert "Coarsest level that agrees with 1 mm: 2 mm, 10.0 s against 100.0 s of wall time (90 % saved)" in md


def test_cli_writes_tables_plot_and_tips(levels, tmp_path):
    out = tmp_path / "out" / "res"
    subprocess.run([*PERICRACK, "study", "accuracy", *map(str, levels),
                    "--agree-with", "0.001", "--fixed-horizon", "3.015e-3", "--tips", str(tmp_path / "tips"),
                    "--out", str(out)], check=True, capture_output=True)
    md = (tmp_path / "out" / "res.md").read_text()
    assert md.count("| paper (1 mm) |") == 3                         # paper, project, fixed tables
    assert (tmp_path / "out" / "res.png").stat().st_size > 0
    assert sorted(p.name for p in (tmp_path / "tips").iterdir()) == \
        ["dx0.00075_tips.csv", "dx0.001_tips.csv", "dx0.002_tips.csv"]
    # tip_lengths on the published series: 0.75 vs 1 mm differ by 10 m/s x the time since 26.1 us
    r = subprocess.run([*PERICRACK, "tips",
                        f"a={tmp_path / 'tips' / 'dx0.00075_tips.csv'}", f"b={tmp_path / 'tips' / 'dx0.001_tips.csv'}"],
                       check=True, capture_output=True, text=True)
    assert "b vs a: largest difference 0.6 mm" in r.stdout
