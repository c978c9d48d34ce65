"""Crack speed from compute crack/tip's path outputs: continuous propagation apart from
coalescence jumps, with the lattice's uncertainty, and seed statistics of random cases.

Input: the Kalthoff-Winkler deck's path.txt (fix ave/time every `tipevery` steps of v_t and
c_<tip>[10..17]: arc length, continuous speed, effective speed, continuous length, jump length,
jumps, branches, branch points), or any file pericrack.analysis.files.read_columns reads with those column names.

Definitions (lengths in m, times in s; dx = lattice spacing):
  continuous length Lc(t)  compute crack/tip value 13: the arc length of the main branch gained
                    by propagation; increments faster than 0.9 c_R are jumps (value 14), not in Lc
  speed(t_i)        least-squares slope of Lc over the samples whose Lc lies within +-advance/2
                    of Lc(t_i) (default advance 5 mm; at least 3 samples, else none); its lattice
                    uncertainty is dx / (duration of those samples): the lengths are resolved to
                    one spacing
  window_speed      least-squares slope of Lc over the samples inside the window (default
                    52.2-91.4 us), lattice uncertainty dx / (window duration)
  max_speed_window  largest speed(t_i) with t_i inside the window, and its time
  tracked           the crack initiated at the notch tip: its path's arc length (value 10)
                    exceeded `initiation` (default 3.015 dx, the decks' horizon: the paper's
                    initiation threshold) at a sample up to the window's end. When it never did
                    (the tip did not crack, e.g. the macro-crack starts on the notch's flank, or
                    its damage zone stayed a few millimetres) its window speeds are undefined
                    (None), not 0, and the seed statistics count it apart; a crack that initiated
                    and then arrested has speed 0
  jumps             (time, length) of every sample whose jump length grew
Seeds (`seed_stats`): median and inter-quartile range (25 and 75 % of numpy's linear
interpolation) and n; edge times of runs that never reach the edge are censored at the run's end
and the median is the Kaplan-Meier one (`km_median`: None when fewer than half reached it).

    /usr/bin/python3 -m pericrack speed RESULT/path.txt --tip tipR --dx 0.001
"""
import argparse
import json
import math

import numpy as np

from .files import read_columns
from .metrics import WINDOW

FIELDS = ["arc", "vcont", "veff", "lcont", "ljump", "njump", "nbranch", "nbranchpt"]


def load_path(path, tip):
    """Arrays t and FIELDS of compute `tip` from a path.txt-like file."""
    names, data = read_columns(path)
    if names is None:
        raise ValueError(f"{path}: no column names")
    low = [n.lower() for n in names]

    def col(name):
        if name.lower() not in low:
            raise ValueError(f"{path}: no column {name} (columns: {names})")
        return data[:, low.index(name.lower())]
    out = {"t": col("v_t")}
    for k, f in enumerate(FIELDS):
        out[f] = col(f"c_{tip}[{10 + k}]")
    return out


def _slope(t, y):
    if len(t) < 3 or t[-1] <= t[0]:
        return None
    return float(np.polyfit(t, y, 1)[0])


def continuous_speed(t, lcont, dx, advance=0.005):
    """speed(t_i) and its lattice uncertainty at every sample (None where undefined)."""
    t, lcont = np.asarray(t, float), np.asarray(lcont, float)
    speed, unc = [], []
    fits = {}     # the fit of each stretch once: samples on one plateau of Lc share their stretch
    for i in range(len(t)):
        # Lc only grows, so the samples within +-advance/2 of Lc(t_i) are one stretch around i
        idx = np.flatnonzero(np.abs(lcont - lcont[i]) <= 0.5 * advance + 1e-12)
        key = (idx[0], idx[-1], len(idx))
        if key not in fits:
            fits[key] = _slope(t[idx], lcont[idx])
        v = fits[key]
        speed.append(v)
        unc.append(dx / (t[idx[-1]] - t[idx[0]]) if v is not None else None)
    return speed, unc


def speed_metrics(series, dx, window=WINDOW, advance=0.005, initiation=None):
    t, lc = np.asarray(series["t"]), np.asarray(series["lcont"])
    inw = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    init = 3.015 * dx if initiation is None else initiation
    res = {"window": list(window), "advance": advance, "dx": dx, "initiation": init}
    res["tracked"] = bool(np.any(np.asarray(series["arc"])[t <= window[1] + 1e-12] > init))
    ws = _slope(t[inw], lc[inw]) if res["tracked"] else None
    res["window_speed"] = ws
    res["window_speed_lattice_unc"] = dx / (t[inw][-1] - t[inw][0]) if ws is not None else None
    sp, un = continuous_speed(t, lc, dx, advance)
    best = [(s, ti, u) for s, ti, u, w in zip(sp, t, un, inw) if w and s is not None] if res["tracked"] else []
    if best:
        s, ti, u = max(best)
        res.update(max_speed_window=s, max_speed_window_time=float(ti), max_speed_window_unc=u)
    allv = [s for s in sp if s is not None]
    res["max_speed_run"] = max(allv) if allv else None
    lj = np.asarray(series["ljump"])
    res["jumps"] = [(float(t[k]), float(lj[k] - lj[k - 1])) for k in range(1, len(t)) if lj[k] > lj[k - 1]]
    res["jump_length"] = float(lj[-1])
    res["continuous_length"] = float(lc[-1])
    res["branches"] = int(np.max(series["nbranch"]))
    res["branch_points"] = int(np.max(series["nbranchpt"]))
    return res


def seed_stats(values):
    """Median, 25 and 75 % quantiles and n of the finite values."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], float)
    if len(v) == 0:
        return {"n": 0, "median": None, "q25": None, "q75": None}
    return {"n": int(len(v)), "median": float(np.median(v)), "q25": float(np.percentile(v, 25)),
            "q75": float(np.percentile(v, 75))}


def km_median(times, censored):
    """Kaplan-Meier median of event times, censored[i] = True when run i ended (at times[i])
    without the event. None when the survival never falls to one half."""
    order = sorted(zip(times, censored), key=lambda p: (p[0], p[1]))
    at_risk, surv = len(order), 1.0
    k = 0
    while k < len(order):
        t = order[k][0]
        events = sum(1 for tt, c in order if tt == t and not c)
        total = sum(1 for tt, c in order if tt == t)
        if events:
            surv *= 1.0 - events / at_risk
            if surv <= 0.5 + 1e-12:
                return float(t)
        at_risk -= total
        k += total
    return None


def plot_speeds(cases, out, c_r=None, window=WINDOW):
    """One panel per case: the continuous speed (median over its runs, band = 25-75 % over the runs,
    dashed = the median lattice uncertainty) against time, jumps as markers, the window shaded.
    cases: {label: [(series, dx), ...]} with series from load_path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(cases)
    cols = min(n, 4)
    rows = (n + cols - 1) // cols
    fig, axs = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False, sharey=True)
    for ax, (label, runs) in zip(axs.flat, cases.items()):
        t = np.asarray(runs[0][0]["t"]) * 1e6
        speeds, uncs = [], []
        for series, dx in runs:
            sp, un = continuous_speed(series["t"], series["lcont"], dx, advance=5 * dx)
            speeds.append([np.nan if v is None else v for v in sp][:len(t)])
            uncs.append([np.nan if u is None else u for u in un][:len(t)])
            for tj, _ in speed_metrics(series, dx, window, 5 * dx)["jumps"]:
                ax.plot(tj * 1e6, 0.02, marker="v", color="C3", ms=4, transform=ax.get_xaxis_transform())
        S, U = np.array(speeds, float), np.array(uncs, float)
        with np.errstate(all="ignore"):
            import warnings
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                med, q25, q75 = np.nanmedian(S, 0), np.nanpercentile(S, 25, 0), np.nanpercentile(S, 75, 0)
                um = np.nanmedian(U, 0)
        ax.axvspan(window[0] * 1e6, window[1] * 1e6, color="0.92", zorder=0)
        ax.fill_between(t, q25, q75, color="C0", alpha=0.3, lw=0, label="25-75 % of cracks")
        ax.plot(t, med, color="C0", lw=1.2, label="median")
        ax.plot(t, med + um, color="C0", lw=0.6, ls="--", label="+- lattice unc.")
        ax.plot(t, med - um, color="C0", lw=0.6, ls="--")
        if c_r:
            ax.axhline(c_r, color="k", lw=0.6, ls=":", label="c_R")
        ax.set_title(f"{label} ({len(runs)} cracks)", fontsize=8)     # both cracks of each run
        ax.set_xlabel("time [us]", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axs.flat[n:]:
        ax.axis("off")
    axs[0][0].set_ylabel("continuous speed [m/s]", fontsize=8)
    axs[0][0].legend(fontsize=6, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file", help="path.txt of a Kalthoff-Winkler run (or a CSV with the same names)")
    ap.add_argument("--tip", default="tipR", help="compute ID whose columns to read (default tipR)")
    ap.add_argument("--dx", type=float, required=True, help="lattice spacing [m]")
    ap.add_argument("--advance", type=float, default=0.005, help="length of advance of the speed fit [m]")
    ap.add_argument("--initiation", type=float,
                    help="arc length [m] the path must exceed to count as initiated (default 3.015 dx)")
    ap.add_argument("--window", type=float, nargs=2, default=[w * 1e6 for w in WINDOW], metavar=("T0", "T1"),
                    help="window [us] (default 52.2 91.4)")
    a = ap.parse_args(argv)
    res = speed_metrics(load_path(a.file, a.tip), a.dx, (a.window[0] * 1e-6, a.window[1] * 1e-6), a.advance,
                        a.initiation)
    print(json.dumps(res, indent=1))
