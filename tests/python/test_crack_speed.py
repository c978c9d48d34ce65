"""pericrack.analysis.speed on synthetic series whose answers are known by construction."""
import math
import subprocess

import numpy as np
import pytest

from pericrack.analysis import speed as cs

from conftest import PERICRACK

DX = 0.001
DT = 0.87e-6


def lattice_series(v, t_end=117e-6, t0=30e-6, jumps=()):
    """A crack running at v from t0, its continuous length resolved to whole spacings; jumps:
    (time, length) added to the jump length."""
    t = np.arange(0, t_end, DT)
    lc = DX * np.floor(np.maximum(0.0, v * (t - t0)) / DX)
    lj = np.zeros_like(t)
    for tj, L in jumps:
        lj[t >= tj] += L
    z = np.zeros_like(t)
    return {"t": t, "lcont": lc, "ljump": lj, "arc": lc + lj, "vcont": z, "veff": z, "njump": z,
            "nbranch": z + 1, "nbranchpt": z}


def test_window_and_local_speed_recover_a_constant_speed():
    s = lattice_series(1300.0)
    m = cs.speed_metrics(s, DX)
    assert abs(m["window_speed"] - 1300.0) <= m["window_speed_lattice_unc"]
    assert m["window_speed_lattice_unc"] == pytest.approx(DX / (91.35e-6 - 52.2e-6), rel=0.05)
    # local speeds: each within its own lattice uncertainty of the true speed
    sp, un = cs.continuous_speed(s["t"], s["lcont"], DX)
    ok = [(v, u) for v, u, t in zip(sp, un, s["t"]) if v is not None and t > 40e-6]
    assert ok and all(abs(v - 1300.0) <= u for v, u in ok)
    assert m["jumps"] == [] and m["jump_length"] == 0.0


def test_jumps_are_listed_and_not_in_the_speed():
    s = lattice_series(900.0, jumps=[(60e-6, 0.006), (75e-6, 0.004)])
    m = cs.speed_metrics(s, DX)
    assert [round(t * 1e6, 2) for t, _ in m["jumps"]] == [round(s["t"][s["t"] >= 60e-6][0] * 1e6, 2),
                                                          round(s["t"][s["t"] >= 75e-6][0] * 1e6, 2)]
    assert [round(L, 6) for _, L in m["jumps"]] == [0.006, 0.004]
    assert abs(m["window_speed"] - 900.0) <= m["window_speed_lattice_unc"]


def test_a_crack_without_a_path_has_no_window_speed_an_arrested_one_has_zero():
    """No path from the notch tip beyond one horizon (arc 0, or a 2 mm damage zone that never
    grows): the speed is undefined, not 0, and the crack is marked untracked; a crack that
    initiated and stopped before the window has speed 0."""
    s = lattice_series(0.0)
    m = cs.speed_metrics(s, DX)
    assert m["tracked"] is False and m["window_speed"] is None and "max_speed_window" not in m
    s["arc"] = np.where(s["t"] > 30e-6, 0.002, 0.0)      # a zone of 2 spacings at the tip
    s["lcont"] = s["arc"].copy()
    assert cs.speed_metrics(s, DX)["tracked"] is False
    assert cs.speed_metrics(s, DX, initiation=0.0015)["tracked"] is True
    s = lattice_series(1000.0, t_end=117e-6)
    stop = s["t"] > 45e-6
    s["lcont"][stop] = s["lcont"][~stop][-1]
    s["arc"] = s["lcont"].copy()
    m = cs.speed_metrics(s, DX)
    assert m["tracked"] is True and m["window_speed"] == pytest.approx(0.0, abs=1e-9)


def test_seed_stats_and_censored_median():
    st = cs.seed_stats([1.0, 2.0, 3.0, 4.0, None])
    assert st == {"n": 4, "median": 2.5, "q25": 1.75, "q75": 3.25}
    # 5 runs: events at 90, 95, 100; two never reach the edge by 117: S(90) = 4/5, S(95) = 0.8 * 3/4
    # = 0.6, S(100) = 0.6 * 2/3 = 0.4 -> 100 (dropping the two censored runs would say 95)
    assert cs.km_median([90, 95, 100, 117, 117], [False, False, False, True, True]) == 100
    # censored early runs leave the risk set: 3 runs, one censored at 50, events at 90 and 100:
    # S(90) = 1 - 1/2 = 0.5 -> 90
    assert cs.km_median([50, 90, 100], [True, False, False]) == 90
    assert cs.km_median([117, 117, 90], [True, True, False]) is None


def test_cli_reads_a_deck_path_file(tmp_path):
    s = lattice_series(1200.0)
    f = tmp_path / "path.txt"
    with open(f, "w") as fh:
        fh.write("# Time-averaged data for fix paths\n# TimeStep v_t " +
                 " ".join(f"c_tipR[{k}]" for k in range(10, 18)) + "\n")
        for i, t in enumerate(s["t"]):
            fh.write(f"{i * 10} {t:.10g} " + " ".join(f"{s[k][i]:.10g}" for k in cs.FIELDS) + "\n")
    out = subprocess.run([*PERICRACK, "speed", str(f), "--dx", str(DX)],
                         capture_output=True, text=True, check=True).stdout
    assert '"window_speed": 1' in out
