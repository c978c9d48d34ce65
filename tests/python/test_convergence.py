"""The convergence study's extrapolation against power laws whose limit and order are known, and
its crack lengths on two coarse levels of the Kalthoff-Winkler reference."""
import math

import numpy as np
import pytest

import pericrack.studies.convergence as cv


def _rows(h, phi, res=1.0):
    return [{"dx": x, "v": f, "resolution": {"v": res}} for x, f in sorted(zip(h, phi), reverse=True)]


@pytest.mark.parametrize("p", [0.7, 1.0, 2.0])
def test_the_observed_order_and_the_limit_of_a_power_law(p):
    # non-uniform refinement (ratios 1.25 and 1.5), as the study's finest levels
    h = (0.4e-3, 0.5e-3, 0.75e-3)
    phi = [1400.0 - 9.0e4 * x ** p * 1e3 ** p * 1e-2 for x in h]
    q, s, ext = cv.observed_order(h, phi)
    assert s == 1 and q == pytest.approx(p, rel=1e-8) and ext == pytest.approx(1400.0, rel=1e-9)


def test_the_interval_holds_the_limit_and_the_levels_are_asymptotic():
    h = [1e-3, 0.75e-3, 0.5e-3, 0.4e-3]
    e = cv.extrapolate(_rows(h, [1300.0 - 60.0 * (x / 1e-3) ** 1.5 for x in h]), "v")
    assert e["asymptotic"] and e["lo"] <= 1300.0 <= e["hi"] and e["ext"] == pytest.approx(1300.0)
    assert e["fit"]["a"] == pytest.approx(1300.0, rel=1e-6) and e["fit"]["p"] == pytest.approx(1.5, rel=1e-4)
    # the same finest triple with a coarse level off the power law: not asymptotic
    e2 = cv.extrapolate(_rows(h, [1100.0] + [1300.0 - 60.0 * (x / 1e-3) ** 1.5 for x in h[1:]]), "v")
    assert not e2["asymptotic"] and e2["ext"] == pytest.approx(1300.0)


def test_oscillating_levels_get_no_extrapolation_and_their_range():
    e = cv.extrapolate(_rows([0.75e-3, 0.5e-3, 0.4e-3], [1270.0, 1301.0, 1290.0], res=5.0), "v")
    assert not e["monotone"] and e["ext"] is None and (e["lo"], e["hi"]) == (1265.0, 1306.0)


def test_resampling_picks_the_nearest_path_samples():
    t = np.arange(0, 101) * 0.44e-6
    got = cv.resampled({"t": t, "arc": t * 2}, 4.35e-6)["t"]
    want = [t[np.argmin(abs(t - w))] for w in np.arange(0, 44.5e-6, 4.35e-6)]
    assert np.allclose(got, want) and len(got) == 11


def test_two_coarse_levels_chord_path_and_side(plugin, tmp_path, monkeypatch):
    monkeypatch.setattr(cv, "DX_LEVELS", [("dx0.003", 0.003, None), ("dx0.002", 0.002, None)])
    monkeypatch.setattr(cv, "M_LEVELS", [])
    cv.run(tmp_path, np_=1, echo=lambda *a: None)
    for name in ("dx0.003", "dx0.002"):
        r = cv.level(tmp_path / name / "reference")
        dx = r["dx"]
        # read tips.txt itself: the tip on the side column (x within dx/2 of the outermost column)
        d = np.loadtxt(tmp_path / name / "reference" / "tips.txt", comments="#")
        xcol = math.floor((0.1 + 0.5 * dx) / dx * (1 + 1e-12)) * dx
        side = d[np.nonzero(d[:, 11] >= xcol - 0.5 * dx)[0][0]]
        assert r["side_us"] == pytest.approx(side[1] * 1e6)
        # a chord is never longer than the path it spans; both start at the notch tip
        assert r["chord_side_mm"] <= r["arc_side_mm"] + 1e-9
        assert r["v_chord"] <= r["v_path"] and r["side_us"] >= r["edge_us"]
        assert 0.5 < r["g_over_g0"] < 5.0


def test_a_jump_between_levels_is_not_extrapolated():
    # the finest level one sample ahead: a large apparent order, no extrapolation, the range kept
    h = [1e-3, 0.75e-3, 0.5e-3, 0.4e-3]
    e = cv.extrapolate(_rows(h, [1264.0, 1275.0, 1301.0, 1347.0], res=100.0), "v")
    assert e["p"] > cv.P_MAX and e["ext"] is None and not e["asymptotic"]
    assert (e["lo"], e["hi"]) == (1175.0, 1447.0)
