"""Statistics of seeded random cases against a reference: intervals, differences,
equivalence, censored edge times. numpy only (no scipy on a bare machine).

Definitions (x, y: values, e.g. a window speed per crack; groups: the run of each value):
  mean_ci(x, groups)
                    mean of the values and its percentile-bootstrap interval (default 95 %,
                    10,000 resamples, a fixed generator seed, so a table is reproducible). The
                    bootstrap resamples runs, not values: the two cracks of a run share its
                    impactor (in the reference they are mirror images, equal to every digit), so
                    they are one sample, and resampling them apart would narrow the interval by
                    up to sqrt(2). Without groups every value is its own run.
  diff_ci(x, y, gx, gy)
                    mean(x) - mean(y) and its bootstrap interval, x and y resampled
                    independently (each by its runs)
  compare(x, y, margin)
                    the difference, its 95 % interval ("resolved" when it excludes 0) and the
                    equivalence test of two one-sided tests at 5 % each: "equivalent" when the
                    90 % interval lies inside (-margin, +margin); neither = not resolved either way
  km_median_ci(t, censored, groups)
                    Kaplan-Meier median of times with runs that end without the event censored
                    at their end (pericrack.analysis.speed km_median) and its bootstrap interval
                    (runs resampled; resamples whose survival never reaches one half count as
                    beyond the run: the upper bound is then None)
  run_means(x, groups), welch(x, y), welch_rows(x, y) (the same per row), welch_interval(x, y, level)
                    the tests of the stated design (pericrack.studies.design): each run's mean,
                    and Welch's t interval of two samples of run values (Welch-Satterthwaite
                    degrees of freedom; t_cdf / t_ppf: Student's t from the regularized
                    incomplete beta function, no scipy)
  wilson(k, n)      Wilson score interval of a proportion (k, n may be effective counts)
A bootstrap interval of n runs under-covers at small n: a nominal 95 % covers 91 % at n = 10 and
93 % at n = 20 for normal data, 88 % and 90 % for a bimodal outcome (80 % of the cracks at
1000 +- 40 m/s, 20 % slowed to 450 +- 60 m/s, as where a micro-crack shields a notch tip)
(1000 trials each: `cd tests/python && /usr/bin/python3 -c "import test_study_stats as t;
print(t.coverage(10, trials=1000), t.coverage(20, trials=1000), t.coverage_bimodal(10,
trials=1000), t.coverage_bimodal(20, trials=1000))"`); read an interval with the n beside it.
"""

import math
from statistics import NormalDist

import numpy as np

from ..analysis.speed import km_median

N_BOOT = 10000
RNG_SEED = 20261215


def _labels(x, groups):
    """The run label of each value; every value its own run without groups."""
    g = list(range(len(x))) if groups is None else list(groups)
    if len(g) != len(x):
        raise ValueError(f"{len(x)} values but {len(g)} group labels")
    return g


def _run_index(labels):
    """0, 1, ... per run label, in the order the runs first appear."""
    runs = {k: i for i, k in enumerate(dict.fromkeys(labels))}
    return np.array([runs[k] for k in labels], int)


def _finite(x, groups=None):
    """(values, run index of each) of the finite values."""
    keep = [(float(v), k) for v, k in zip(x, _labels(x, groups)) if v is not None and np.isfinite(v)]
    return np.array([v for v, _ in keep], float), _run_index([k for _, k in keep])


def _boot_means(x, g, n_boot, rng):
    """Means of n_boot resamples of the runs (with replacement, as many as there are)."""
    n_runs = g.max() + 1
    s, c = np.bincount(g, x, n_runs), np.bincount(g, minlength=n_runs)
    idx = rng.integers(0, n_runs, size=(n_boot, n_runs))
    return s[idx].sum(axis=1) / c[idx].sum(axis=1)


def mean_ci(x, level=0.95, n_boot=N_BOOT, seed=RNG_SEED, groups=None):
    """(mean, lo, hi, n runs) of the finite values; lo = hi = None for fewer than 2 runs."""
    x, g = _finite(x, groups)
    if len(x) == 0:
        return None, None, None, 0
    n = int(g.max()) + 1
    if n < 2:
        return float(x.mean()), None, None, 1
    m = _boot_means(x, g, n_boot, np.random.default_rng(seed))
    a = 100 * (1 - level) / 2
    return float(x.mean()), float(np.percentile(m, a)), float(np.percentile(m, 100 - a)), n


def diff_ci(x, y, level=0.95, n_boot=N_BOOT, seed=RNG_SEED, gx=None, gy=None):
    """(mean(x) - mean(y), lo, hi); None bounds when both have fewer than 2 runs."""
    (x, gx), (y, gy) = _finite(x, gx), _finite(y, gy)
    if len(x) == 0 or len(y) == 0:
        return None, None, None
    d = float(x.mean() - y.mean())
    if gx.max() < 1 and gy.max() < 1:
        return d, None, None
    rng = np.random.default_rng(seed)
    bx = _boot_means(x, gx, n_boot, rng) if gx.max() > 0 else np.full(n_boot, x.mean())
    by = _boot_means(y, gy, n_boot, rng) if gy.max() > 0 else np.full(n_boot, y.mean())
    a = 100 * (1 - level) / 2
    diffs = bx - by
    return d, float(np.percentile(diffs, a)), float(np.percentile(diffs, 100 - a))


def compare(x, y, margin, alpha=0.05, n_boot=N_BOOT, seed=RNG_SEED, gx=None, gy=None):
    """Difference of x against the reference y (gx, gy: their runs): resolved (95 % interval
    excludes 0), equivalent (90 % interval inside +-margin: two one-sided tests at alpha each)
    or neither."""
    d, lo, hi = diff_ci(x, y, 1 - alpha, n_boot, seed, gx, gy)
    _, elo, ehi = diff_ci(x, y, 1 - 2 * alpha, n_boot, seed, gx, gy)
    res = {"diff": d, "lo": lo, "hi": hi, "eq_lo": elo, "eq_hi": ehi, "margin": margin}
    known = lo is not None
    res["resolved"] = bool(known and (lo > 0 or hi < 0))
    res["equivalent"] = bool(known and -margin < elo and ehi < margin)
    return res


def km_median_ci(times, censored, level=0.95, n_boot=2000, seed=RNG_SEED, groups=None):
    """(median, lo, hi) of event times with censoring (groups: the run of each; runs are
    resampled); None where not reached."""
    t = np.asarray(times, float)
    c = np.asarray(censored, bool)
    g = _run_index(_labels(t, groups))
    med = km_median(list(t), list(c))
    members = [np.flatnonzero(g == k) for k in range(int(g.max()) + 1)] if len(g) else []
    if len(members) < 2:
        return med, None, None
    rng = np.random.default_rng(seed)
    meds = []
    for _ in range(n_boot):
        i = np.concatenate([members[k] for k in rng.integers(0, len(members), len(members))])
        m = km_median(list(t[i]), list(c[i]))
        meds.append(np.inf if m is None else m)
    meds = np.sort(meds)
    a = (1 - level) / 2    # order statistics (no interpolation across an infinite bound)
    lo, hi = meds[int(np.floor(a * (n_boot - 1)))], meds[int(np.ceil((1 - a) * (n_boot - 1)))]
    return med, (None if not np.isfinite(lo) else float(lo)), (None if not np.isfinite(hi) else float(hi))


# --- tests on run means (the group-sequential design, pericrack.studies.design) -------------

def run_means(x, groups=None):
    """The mean of each run's finite values (runs in the order they first appear); a run without
    a finite value has none."""
    x, g = _finite(x, groups)
    if len(x) == 0:
        return np.array([], float)
    return np.bincount(g, x) / np.bincount(g)


def _betacf(a, b, x, iters=300, eps=1e-15):
    """Continued fraction of the regularized incomplete beta function (Lentz's method)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, iters + 1):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < eps:
            break
    return h


def _betainc(a, b, x):
    """Regularized incomplete beta I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbt = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(lbt) * _betacf(a, b, x) / a
    return 1.0 - math.exp(lbt) * _betacf(b, a, 1.0 - x) / b


def t_cdf(t, df):
    """P(T <= t) of Student's t with df (real, > 0) degrees of freedom."""
    p = 0.5 * _betainc(0.5 * df, 0.5, df / (df + t * t))
    return 1.0 - p if t > 0 else p


def t_ppf(p, df):
    """The p-quantile of Student's t (bisection on t_cdf)."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"quantile {p} outside (0, 1)")
    lo, hi = -1.0, 1.0
    while t_cdf(lo, df) > p:
        lo *= 2.0
    while t_cdf(hi, df) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if t_cdf(mid, df) < p else (lo, mid)
        if hi - lo < 1e-12 * max(1.0, abs(mid)):
            break
    return 0.5 * (lo + hi)


def welch_rows(x, y):
    """Welch's difference of means, its standard error and the Welch-Satterthwaite degrees of
    freedom for each row of x (k, n) against the same row of y (k, m), n, m >= 2 (NaN df where
    both variances are 0)."""
    vx, vy = x.var(axis=1, ddof=1) / x.shape[1], y.var(axis=1, ddof=1) / y.shape[1]
    se2 = vx + vy
    with np.errstate(divide="ignore", invalid="ignore"):
        df = se2 ** 2 / (vx ** 2 / (x.shape[1] - 1) + vy ** 2 / (y.shape[1] - 1))
    return x.mean(axis=1) - y.mean(axis=1), np.sqrt(se2), df


def welch(x, y):
    """(mean(x) - mean(y), its standard error, Welch-Satterthwaite degrees of freedom) of two
    samples of run values; None when either has fewer than 2 values."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2 or len(y) < 2:
        return None
    d, se, df = (float(v[0]) for v in welch_rows(x[None], y[None]))
    if se == 0.0:
        return d, 0.0, float(len(x) + len(y) - 2)
    return d, se, df


def welch_interval(x, y, level):
    """(difference, lo, hi) of the two-sided Welch t interval at level; None bounds when it is
    undefined (fewer than 2 runs on a side)."""
    w = welch(x, y)
    if w is None:
        d = float(np.mean(x) - np.mean(y)) if len(x) and len(y) else None
        return d, None, None
    d, se, df = w
    q = t_ppf(0.5 + 0.5 * level, df)
    return d, d - q * se, d + q * se


def wilson(k, n, level=0.95):
    """Wilson score interval of a proportion k/n (k and n may be fractional: effective counts)."""
    if n <= 0:
        return None, None
    z = NormalDist().inv_cdf(0.5 + 0.5 * level)
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, c - h), min(1.0, c + h)
