"""The micro-crack study's stated design: a group-sequential test of each configuration
against the perturbed references, with O'Brien-Fleming boundaries at the looks the study uses,
and its error rates by simulation.

Design (stated before the runs that complete it; pericrack.studies.microcrack applies it):
  unit          the run: its value is the mean of its two cracks' values
  looks         after 10, 15 and 20 seeds of a configuration (LOOKS; information fractions
                0.5, 0.75, 1), against the twenty perturbed references (REF_RUNS)
  test          Welch's t on the run values, at the look's nominal level: the two-sided
                O'Brien-Fleming boundary c_k = C / sqrt(t_k) of overall 5 % ("resolved"), and,
                for equivalence, two one-sided tests, each with the one-sided O'Brien-Fleming
                boundary of overall 5 % ("equivalent": the interval of the two one-sided levels
                inside +-margin)
  stopping      at 10 or 15 seeds a configuration stops when it is resolved or equivalent at
                the primary margin (MARGINS[0]); otherwise it runs to the next look; at 20 it
                stops with whatever verdict it has
  margins       MARGINS: 25 m/s (primary) and 50 m/s; the page derives them
A configuration short of its next look is pending: its interval is shown, no verdict.

boundaries(t, alpha, kind, sides): the constants c_k on the z scale, computed by numerical
integration of the Brownian motion of the score (Jennison & Turnbull, Group Sequential Methods,
ch. 19): "obf" c_k = C / sqrt(t_k), "pocock" c_k = C.

    /usr/bin/python3 -m pericrack study microcrack errors [--trials 2000] [--seed 1]
simulates the error rates of this design, of a fixed n = 20 and of the former sequential rule
(bootstrap intervals at nominal levels, looks at 10, 15, 20, margin 50 m/s) at the measured run
spreads (error_rates).
"""
import math
from statistics import NormalDist

import numpy as np

from . import stats as st
from ..output.tables import markdown

LOOKS = (10, 15, 20)
REF_RUNS = 20
ALPHA = 0.05
MARGINS = (25.0, 50.0)
PRIMARY = MARGINS[0]
_N = NormalDist()


def _cross_probability(t, c, sides, grid=801):
    """P(the z statistic leaves the continuation region at some look) under no effect, for
    boundaries c at information fractions t; sides 2: |Z_k| >= c_k, sides 1: Z_k >= c_k."""
    t = np.asarray(t, float)
    c = np.asarray(c, float)
    w = np.linspace(-c[0] * math.sqrt(t[0]) if sides == 2 else -9 * math.sqrt(t[0]),
                    c[0] * math.sqrt(t[0]), grid)
    f = np.exp(-0.5 * w * w / t[0]) / math.sqrt(2 * math.pi * t[0])
    cont = np.trapz(f, w)
    crossed = 1.0 - cont
    for k in range(1, len(t)):
        dt = t[k] - t[k - 1]
        hi = c[k] * math.sqrt(t[k])
        lo = -hi if sides == 2 else -9 * math.sqrt(t[k])
        w2 = np.linspace(lo, hi, grid)
        kern = np.exp(-0.5 * (w2[:, None] - w[None, :]) ** 2 / dt) / math.sqrt(2 * math.pi * dt)
        f2 = np.trapz(kern * f[None, :], w, axis=1)
        cont2 = np.trapz(f2, w2)
        crossed += cont - cont2
        w, f, cont = w2, f2, cont2
    return float(crossed)


def boundaries(t, alpha=ALPHA, kind="obf", sides=2):
    """z-scale boundaries at information fractions t (increasing, last 1) with overall level
    alpha: O'Brien-Fleming ("obf", C / sqrt(t_k)) or Pocock ("pocock", constant)."""
    t = np.asarray(t, float)
    shape = 1.0 / np.sqrt(t) if kind == "obf" else np.ones_like(t)
    if kind not in ("obf", "pocock"):
        raise ValueError(f"unknown boundary {kind!r}: obf or pocock")
    lo, hi = 1.0, 6.0
    for _ in range(34):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _cross_probability(t, mid * shape, sides) > alpha else (lo, mid)
    return [float(x) for x in 0.5 * (lo + hi) * shape]


def nominal_levels(looks=LOOKS, alpha=ALPHA):
    """{look: (two-sided nominal alpha of the resolution test, one-sided nominal alpha of each of
    the equivalence test's two one-sided tests)}."""
    t = [n / looks[-1] for n in looks]
    two, one = boundaries(t, alpha, "obf", 2), boundaries(t, alpha, "obf", 1)
    return {n: (2 * (1 - _N.cdf(a)), 1 - _N.cdf(b)) for n, a, b in zip(looks, two, one)}


LEVELS = None


def levels():
    """nominal_levels() of the design, computed once."""
    global LEVELS
    if LEVELS is None:
        LEVELS = nominal_levels()
    return LEVELS


def test_at(x, y, look, margins=MARGINS, lv=None):
    """The design's tests of run values x against reference runs y at a look: the difference,
    the resolution interval (two-sided nominal level), the equivalence interval (the one-sided
    levels), and per margin: equivalent (inside), beyond (entirely past it)."""
    a2, a1 = (lv or levels())[look]
    d, lo, hi = st.welch_interval(x, y, 1 - a2)
    _, elo, ehi = st.welch_interval(x, y, 1 - 2 * a1)
    res = {"diff": d, "lo": lo, "hi": hi, "eq_lo": elo, "eq_hi": ehi, "look": look,
           "level": 1 - a2, "eq_level": 1 - 2 * a1}
    known = lo is not None
    res["resolved"] = bool(known and (lo > 0 or hi < 0))
    res["equivalent"] = {m: bool(known and -m < elo and ehi < m) for m in margins}
    res["beyond"] = {m: bool(known and (ehi < -m or elo > m)) for m in margins}
    return res


def evaluate(x, y, looks=LOOKS, primary=PRIMARY, margins=MARGINS):
    """The design applied to a configuration's run values x (seed order) against the reference
    runs y: the first look where it stops (resolved, or equivalent at the primary margin; the
    last look in any case) with its tests, or pending with the next look and the n so far."""
    for look in looks:
        if len(x) < look:
            return {"pending": True, "n": len(x), "next": look, "N": looks[-1]}
        r = test_at(np.asarray(x[:look], float), y, look, margins)
        if r["resolved"] or r["equivalent"][primary] or look == looks[-1]:
            return dict(r, pending=False, n=look, N=looks[-1])
    raise AssertionError("unreachable")


def label(r, margin, unit="m/s", words=("slower", "faster")):
    """The verdict at one margin of a finished evaluation, or 'pending (n of N)'."""
    if r.get("pending"):
        return f"pending ({r['n']} of {r['N']})"
    eq, past = r["equivalent"][margin], r["beyond"][margin]
    if r["resolved"]:
        w = words[0] if r["diff"] < 0 else words[1]
        if eq:
            return f"{w}, within +-{margin:g} {unit}"
        return f"{w} by more than {margin:g} {unit}" if past else w
    return f"equivalent (+-{margin:g} {unit})" if eq else "not resolved"


# --- error rates by simulation ---------------------------------------------------------------

def _tq(p, df):
    """t quantiles for an array of df (rounded to 0.1 and cached: the design's levels are few)."""
    out = np.empty_like(df)
    cache = {}
    for i, v in enumerate(np.round(df, 1)):
        k = (p, float(v))
        if k not in cache:
            cache[k] = st.t_ppf(p, max(float(v), 1.0))
        out[i] = cache[k]
    return out


def _sequential(trials, looks, decide):
    """Per trial: (resolved, equivalent, n used) of a rule that stops at the first look where
    decide(look) -> (resolved, equivalent) arrays says either, or at the last look."""
    done = np.zeros(trials, bool)
    res, eq, n = np.zeros(trials, bool), np.zeros(trials, bool), np.full(trials, looks[-1])
    for look in looks:
        r, e = decide(look)
        stop = ~done & (r | e | (look == looks[-1]))
        res[stop], eq[stop], n[stop] = r[stop], e[stop], look
        done |= stop
    return res, eq, n


def _gs(x, y, looks, lv, margin, final_only=False):
    """The group-sequential rule with nominal levels lv (a fixed design: final_only)."""
    def decide(look):
        a2, a1 = lv[look]
        d, se, df = st.welch_rows(x[:, :look], y)
        q1 = _tq(1 - a1, df) * se
        return np.abs(d) > _tq(1 - a2 / 2, df) * se, (d - q1 > -margin) & (d + q1 < margin)
    return _sequential(x.shape[0], looks[-1:] if final_only else looks, decide)


def _boot_rule(x, y, looks, margin, rng, n_boot):
    """The former sequential rule: percentile-bootstrap 95 % (resolved) and 90 % (equivalent)
    intervals at nominal levels, stop at a look when either decides."""
    def boot_means(v, size):
        out = np.empty((v.shape[0], n_boot))
        for a in range(0, v.shape[0], 100):
            c = v[a:a + 100]
            i = rng.integers(0, size, (c.shape[0], n_boot, size))
            out[a:a + 100] = np.take_along_axis(c[:, None, :size], i, 2).mean(2)
        return out

    def decide(look):
        dd = boot_means(x, look) - boot_means(y, y.shape[1])
        lo, hi = np.percentile(dd, 2.5, axis=1), np.percentile(dd, 97.5, axis=1)
        elo, ehi = np.percentile(dd, 5, axis=1), np.percentile(dd, 95, axis=1)
        return (lo > 0) | (hi < 0), (elo > -margin) & (ehi < margin)
    return _sequential(x.shape[0], looks, decide)


def error_rates(run_sd, ref_sd, trials=2000, seed=1, looks=LOOKS, ref_runs=REF_RUNS, margins=MARGINS,
                n_boot=1000):
    """Rows (design, run sd, true effect, what is measured, rate, mean n) of simulated normal run
    values against ref_runs normal reference runs: the false "resolved" rate at no effect and the
    false "equivalent" rate at an effect on the margin, for this design (group-sequential
    O'Brien-Fleming), a fixed n = looks[-1] at 5 % and the former rule (bootstrap, nominal
    levels, margin 50 m/s)."""
    rng = np.random.default_rng(seed)
    lv = levels()
    fixed = {looks[-1]: (ALPHA, ALPHA)}
    rows = []
    # (true effect, the margin the rule stops on, what is counted)
    cases = ([(0.0, PRIMARY, "false resolved"), (0.0, PRIMARY, "equivalent (+-25), wanted")]
             + [(-m, m, f"false equivalent (+-{m:g})") for m in margins]
             + [(-POWER_EFFECT, PRIMARY, "resolved, wanted")])
    for sd in run_sd:
        for effect, m, what in cases:
            x = rng.normal(effect, sd, (trials, looks[-1]))
            y = rng.normal(0.0, ref_sd, (trials, ref_runs))
            designs = [("group-sequential O'Brien-Fleming (this design)", _gs(x, y, looks, lv, m)),
                       (f"fixed n = {looks[-1]}, 5 %", _gs(x, y, looks, fixed, m, final_only=True))]
            if m == 50.0 or what == "false resolved":
                designs.append(("former rule (bootstrap, nominal levels, margin 50)",
                                _boot_rule(x, y, looks, 50.0, rng, n_boot)))
            for name, (r, e, n) in designs:
                rate = e.mean() if "equivalent" in what else r.mean()
                rows.append((name, sd, effect, what, float(rate), float(n.mean())))
    return rows


POWER_EFFECT = 61.0   # m/s: the paper's n0 effect (1345 -> 1284 m/s)


def error_table(rows, trials, seed, ref_sd, ref_runs=REF_RUNS):
    """The markdown lines of error_rates' rows."""
    lines = [f"{trials} simulated studies per line (generator seed {seed}), normal run values against "
             f"{ref_runs} reference runs of sd {ref_sd:.1f} m/s:", ""]
    return lines + markdown(["design", "run sd [m/s]", "true effect [m/s]", "verdict counted", "rate",
                                  "mean seeds used"],
                                 [[d, f"{sd:.0f}", f"{eff:+.0f}", what, f"{100 * rate:.1f} %", f"{n:.1f}"]
                                  for d, sd, eff, what, rate, n in rows])
