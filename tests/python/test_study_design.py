"""pericrack.studies.design and the tests it uses: boundaries against published constants, the t
quantile against printed tables, the Welch and Wilson intervals' coverage measured by simulation,
and the design's error rates against those of the former sequential rule."""
import numpy as np
import pytest

from pericrack.studies import design as gs
from pericrack.studies import stats as st


@pytest.mark.parametrize("k, pocock, obf", [(2, 2.178, 1.977), (3, 2.289, 2.004), (5, 2.413, 2.040)])
def test_boundaries_are_the_published_constants(k, pocock, obf):
    # Jennison & Turnbull, Group Sequential Methods (2000), tables 2.1 (Pocock C_P) and 2.3
    # (O'Brien-Fleming C_B), two-sided 5 %, K equally spaced looks
    t = np.arange(1, k + 1) / k
    assert gs.boundaries(t, 0.05, "pocock")[0] == pytest.approx(pocock, abs=2e-3)
    b = gs.boundaries(t, 0.05, "obf")
    assert b[-1] == pytest.approx(obf, abs=2e-3)
    # the O'Brien-Fleming shape: the first look asks for sqrt(K) times the last one's z
    assert b[0] / b[-1] == pytest.approx(np.sqrt(k), rel=1e-9)


def test_one_look_is_the_fixed_test():
    assert gs.boundaries([1.0], 0.05, "obf")[0] == pytest.approx(1.95996, abs=1e-3)
    assert gs.boundaries([1.0], 0.05, "obf", sides=1)[0] == pytest.approx(1.64485, abs=1e-3)


def test_the_design_spends_little_at_its_first_look():
    lv = gs.nominal_levels()
    assert sorted(lv) == [10, 15, 20]
    a10, a15, a20 = (lv[n][0] for n in (10, 15, 20))
    assert a10 < 0.006 < a15 < a20 < 0.05 and a20 > 0.04


@pytest.mark.parametrize("p, df, value", [(0.975, 10, 2.228), (0.95, 5, 2.015), (0.995, 20, 2.845),
                                          (0.975, 1, 12.706), (0.9, 30, 1.310)])
def test_t_quantile_is_the_printed_table(p, df, value):
    assert st.t_ppf(p, df) == pytest.approx(value, abs=1e-3)
    assert st.t_ppf(1 - p, df) == pytest.approx(-value, abs=1e-3)


@pytest.mark.parametrize("n", [10, 20])
def test_welch_interval_covers_as_stated(n):
    # unequal spreads, as a configuration (79 m/s) against ten references (19 m/s)
    rng = np.random.default_rng(11)
    trials, hit = 2000, 0
    for _ in range(trials):
        x, y = rng.normal(-30.0, 79.0, n), rng.normal(0.0, 19.0, 10)
        _, lo, hi = st.welch_interval(x, y, 0.95)
        hit += lo < -30.0 < hi
    assert 0.935 <= hit / trials <= 0.965, hit / trials


def test_wilson_interval_covers_a_rare_outcome():
    # 2 of 20 cracks not running in truth: the Wilson interval covers near 95 % (a Wald interval
    # would cover far less at this p and n)
    rng = np.random.default_rng(3)
    k = rng.binomial(20, 0.1, 4000)
    cover = np.mean([lo <= 0.1 <= hi for lo, hi in (st.wilson(int(x), 20) for x in k)])
    assert 0.92 <= cover <= 0.99, cover
    lo, hi = st.wilson(0, 10)
    assert lo == pytest.approx(0.0, abs=1e-12) and hi == pytest.approx(0.2775, abs=1e-3)


def test_a_large_effect_stops_at_the_first_look_and_no_effect_runs_to_the_last():
    rng = np.random.default_rng(4)
    ref = rng.normal(1100.0, 19.0, 10)
    slow = gs.evaluate(list(rng.normal(800.0, 80.0, 20)), ref)
    assert not slow["pending"] and slow["n"] == 10 and slow["resolved"]
    assert gs.label(slow, 50.0) == "slower by more than 50 m/s"
    null = list(rng.normal(1100.0, 80.0, 20))
    e10 = gs.evaluate(null[:10], ref)
    assert e10["pending"] and e10["next"] == 15 and gs.label(e10, 25.0) == "pending (10 of 20)"
    e20 = gs.evaluate(null, ref)
    assert not e20["pending"] and e20["n"] == 20
    # at 12 seeds the design waits for its look at 15 (it never decides between looks)
    assert gs.evaluate(null[:12], ref)["pending"]
    # a small shift of tight runs: resolved at the first look, and inside both margins
    tight = gs.evaluate(list(rng.normal(1085.0, 3.0, 20)), rng.normal(1100.0, 2.0, 10))
    assert tight["n"] == 10 and tight["resolved"]
    assert gs.label(tight, 25.0) == "slower, within +-25 m/s" and gs.label(tight, 50.0) == "slower, within +-50 m/s"


def test_the_design_controls_the_errors_the_former_rule_inflated():
    rows = gs.error_rates([79.0], 18.9, trials=600, seed=2, n_boot=300)
    rate = {(d.split(" (")[0].split(",")[0], what): r for d, _, _, what, r, _ in rows}
    design = "group-sequential O'Brien-Fleming"
    former = "former rule"
    assert rate[(design, "false resolved")] <= 0.07
    assert rate[(former, "false resolved")] >= 0.09
    assert rate[(design, "false equivalent (+-50)")] <= 0.07
    assert rate[(former, "false equivalent (+-50)")] > rate[(design, "false equivalent (+-50)")]
    assert rate[(design, "resolved, wanted")] >= 0.7


def test_the_design_holds_its_level_on_shielded_tip_mixtures():
    # both arms hold shielded tips (10 % of the cracks at 0-550 m/s, the others 1000 +- 60 m/s),
    # as an orientation contrast does: the run values are skewed, not normal, and Welch's t at
    # the design's looks still resolves a null difference about 5 % of the time (1500 trials:
    # 5.3 %)
    rng = np.random.default_rng(3)

    def runs(n):
        c = np.where(rng.random((n, 2)) < 0.1, rng.uniform(0.0, 550.0, (n, 2)), rng.normal(1000.0, 60.0, (n, 2)))
        return c.mean(axis=1)
    trials = 800
    false = sum(gs.evaluate(list(runs(20)), runs(10))["resolved"] for _ in range(trials))
    assert false / trials <= 0.075, false / trials
