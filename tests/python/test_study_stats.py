"""pericrack.studies.stats against known distributions: coverage of its intervals measured by
simulation, equivalence and difference decisions on samples whose truth is known, the censored
median on a textbook case."""

import numpy as np
import pytest

from pericrack.studies import stats as st


def coverage(n, trials=300, level=0.95):
    rng = np.random.default_rng(1)
    hit = 0
    for k in range(trials):
        x = rng.normal(1000.0, 80.0, n)
        _, lo, hi, _ = st.mean_ci(x, level=level, n_boot=2000, seed=k)
        hit += lo < 1000.0 < hi
    return hit / trials


def coverage_bimodal(n, trials=300, level=0.95):
    """Coverage for the shielded-tip outcome's shape: 80 % of the cracks run at 1000 +- 40 m/s, 20 %
    are slowed to 450 +- 60 m/s (docs/microcracks.md), true mean 890 m/s."""
    rng = np.random.default_rng(2)
    hit = 0
    for k in range(trials):
        x = np.where(rng.random(n) < 0.2, rng.normal(450.0, 60.0, n), rng.normal(1000.0, 40.0, n))
        _, lo, hi, _ = st.mean_ci(x, level=level, n_boot=2000, seed=k)
        hit += lo < 890.0 < hi
    return hit / trials


def test_interval_of_a_bimodal_outcome_covers_nearly_as_stated():
    # a mixture is the hard case of a percentile bootstrap at small n: measured, it covers
    # 88 % at n = 10 and 90 % at n = 20 (1000 trials); the page states it
    c = coverage_bimodal(10)
    assert 0.80 <= c <= 0.97, c


@pytest.mark.parametrize("n", [10, 20])
def test_mean_interval_covers_the_true_mean(n):
    # nominal 95 %: the percentile bootstrap under-covers a little at small n (a known property)
    c = coverage(n)
    assert 0.88 <= c <= 0.99, c


def test_interval_width_shrinks_as_one_over_root_n():
    rng = np.random.default_rng(3)
    w = {}
    for n in (10, 40):
        widths = []
        for k in range(40):
            _, lo, hi, _ = st.mean_ci(rng.normal(0.0, 1.0, n), n_boot=2000, seed=k)
            widths.append(hi - lo)
        w[n] = np.mean(widths)
    # sigma = 1: the 95 % width is about 2 x 1.96 / sqrt(n)
    assert w[40] == pytest.approx(2 * 1.96 / np.sqrt(40), rel=0.15)
    assert w[10] / w[40] == pytest.approx(2.0, rel=0.15)


def test_same_distribution_is_equivalent_and_shifted_one_is_resolved():
    rng = np.random.default_rng(5)
    ref = rng.normal(1100.0, 30.0, 40)
    same = rng.normal(1100.0, 30.0, 40)
    slow = rng.normal(950.0, 30.0, 40)
    r = st.compare(same, ref, margin=50.0)
    assert r["equivalent"] and not r["resolved"]
    r = st.compare(slow, ref, margin=50.0)
    assert r["resolved"] and not r["equivalent"] and r["hi"] < 0
    assert r["diff"] == pytest.approx(np.mean(slow) - np.mean(ref))
    # too few, too noisy runs: neither decision can be made
    r = st.compare(rng.normal(1080.0, 300.0, 4), ref, margin=50.0)
    assert not r["equivalent"] and not r["resolved"]


def test_single_values_have_no_interval():
    assert st.mean_ci([3.0, None]) == (3.0, None, None, 1)
    d, lo, hi = st.diff_ci([1.0], [2.0])
    assert d == -1.0 and lo is None and hi is None


def test_censored_median_and_its_interval():
    # 6 runs, 2 of them end at 117 us without reaching the edge: survival 5/6, 4/6, 3/6 at
    # 95, 100, 104: the Kaplan-Meier median is 104
    t = [95.0, 100.0, 104.0, 110.0, 117.0, 117.0]
    c = [False, False, False, False, True, True]
    med, lo, hi = st.km_median_ci(t, c)
    assert med == 104.0
    assert lo <= 104.0 and (hi is None or hi >= 104.0)
    # most runs censored: the median is not reached and the interval is open above
    med, lo, hi = st.km_median_ci([90.0, 117.0, 117.0, 117.0], [False, True, True, True])
    assert med is None and hi is None


def test_the_two_cracks_of_a_run_are_one_sample():
    # the reference's two cracks are mirror images: 10 runs give 20 equal pairs. Resampled by
    # run, the pairs give the interval of the 10 runs; resampled as 20 values (the flaw this
    # fixes) it came out about sqrt(2) narrower
    rng = np.random.default_rng(7)
    runs = rng.normal(1100.0, 20.0, 10)
    pairs = np.repeat(runs, 2)
    g = np.repeat(np.arange(10), 2)
    m1, lo1, hi1, n1 = st.mean_ci(runs)
    m2, lo2, hi2, n2 = st.mean_ci(pairs, groups=g)
    assert (m2, n2) == pytest.approx((m1, 10))
    assert (hi2 - lo2) == pytest.approx(hi1 - lo1, rel=0.02)
    _, lo3, hi3, n3 = st.mean_ci(pairs)
    assert n3 == 20 and (hi3 - lo3) < 0.8 * (hi1 - lo1)
    # the same in a comparison, and for the censored median (an edge time per crack)
    d1 = st.compare(runs - 60.0, runs, 50.0)
    d2 = st.compare(pairs - 60.0, pairs, 50.0, gx=g, gy=g)
    assert d2["hi"] - d2["lo"] == pytest.approx(d1["hi"] - d1["lo"], rel=0.05)
    t = rng.normal(95.0, 3.0, 10)
    _, klo1, khi1 = st.km_median_ci(t, [False] * 10)
    _, klo2, khi2 = st.km_median_ci(np.repeat(t, 2), [False] * 20, groups=g)
    assert (klo2, khi2) == pytest.approx((klo1, khi1), abs=1.5)


def test_a_missing_value_drops_the_crack_not_its_run():
    # a run with one untracked crack (None) still counts with its other crack
    m, lo, hi, n = st.mean_ci([1.0, None, 3.0, 5.0, 7.0, 9.0], groups=[0, 0, 1, 1, 2, 2])
    assert n == 3 and m == pytest.approx(5.0)
    with pytest.raises(ValueError, match="group labels"):
        st.mean_ci([1.0, 2.0], groups=[0])
