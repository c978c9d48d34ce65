#!/usr/bin/python3
"""Figure and numbers of the crack-branching example (examples/branching/branching.in).

    /usr/bin/python3 examples/branching/plot.py OUT [--png FILE] [--window US] [--json FILE]
                                                    [--reference CSV | --no-reference]

OUT is the deck's output folder (tips.txt, dump.0.lammpstrj, dump.final.lammpstrj). Prints the
measured numbers (initiation and branching times, crack speeds, where the crack splits) and writes
a figure: the damage at the end (mean over the thickness, axes in mm, colour bar) and the crack
speed against time with the Rayleigh speed and the branching time marked. The numbers go to
OUT/summary.json as well (or --json FILE).

Definitions (docs/branching.md):
* arc length L(t): compute crack/tip's arc length of the main branch of the through-thickness
  path (tips.txt column c_tip[10]);
* speed: the slope of a least-squares line through L(t) over a sliding window (--window, 2 us by
  default), so that a tip resolved to one spacing per sample gives a usable speed; the compute's
  own continuous speed per sample (c_tip[11]) is drawn as points;
* initiation: the first sample with L > 0; branching: the first sample at which the compute counts
  two branches (c_tip[16] >= 2, each side branch at least two horizons long);
* mean speed before branching: (L(t_b) - L(t_i)) / (t_b - t_i); before and after the final split
  (below): the same from t_i to the time t_s the tip reached it, and from t_s to the end (the main
  branch then follows one of the two branches);
* mean speed over a window [t0, t1] (--compare, 10-40 us by default): (L(t1) - L(t0)) / (t1 - t0),
  and the same for the reference speed trace (--reference; by default the digitized Ha & Bobaru
  2010 Fig. 11(d) curve next to this script, see its header for where it comes from): the mean of
  its piecewise-linear speed over the window, drawn on the speed panel;
* split position: the smallest x (ahead of the notch tip) of a lattice column line that crosses two
  separate bands of through-cracked columns in the final damage (a column is cracked through when
  at least half of its layers have damage above 0.3, the compute's own rule); it includes side
  branches that arrest. The final split: the start of the last run of such lines that reaches
  the right face (where the branches that run to the edge part), and the time at which the
  compute's tip first reached that x.
"""
import argparse
import json
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
DEFAULT_REF = HERE / "ha_bobaru_2010_fig11d_digitized.csv"
sys.path.insert(0, str(HERE.parents[1]))     # the checkout: a script of it uses its package
from pericrack.analysis.files import read_columns  # noqa: E402  (the project's fix ave/time reader)


def read_tips(path):
    """tips.txt of fix ave/time: a dict column name -> array."""
    names, data = read_columns(path)
    return {n: data[:, k] for k, n in enumerate(names)}


def read_dump(path):
    """One-frame LAMMPS text dump: (column names, array sorted by id)."""
    lines = open(path).read().split("\n")
    try:
        k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    except StopIteration:
        raise SystemExit(f"{path}: no ITEM: ATOMS section")
    cols = lines[k].split()[2:]
    data = np.loadtxt(lines[k + 1:], ndmin=2)
    data = data[np.argsort(data[:, cols.index("id")])]
    return cols, data


def column_grid(ref, final, dx=None):
    """Damage on the lattice: array [layer, row, column] and the x, y of the columns' centres."""
    cr, r = ref
    cf, f = final
    if not np.array_equal(r[:, cr.index("id")], f[:, cf.index("id")]):
        raise SystemExit("the reference and final dumps hold different particles")
    x, y, z = (r[:, cr.index(c)] for c in ("x", "y", "z"))
    if dx is None:
        ux = np.unique(np.round(x, 12))
        dx = float(np.min(np.diff(ux)))
    ix = np.rint((x - x.min()) / dx).astype(int)
    iy = np.rint((y - y.min()) / dx).astype(int)
    iz = np.rint((z - z.min()) / dx).astype(int)
    grid = np.full((iz.max() + 1, iy.max() + 1, ix.max() + 1), np.nan)
    grid[iz, iy, ix] = f[:, cf.index("c_dmg")]
    xc = x.min() + dx * np.arange(ix.max() + 1)
    yc = y.min() + dx * np.arange(iy.max() + 1)
    return grid, xc, yc, dx


def split_x(grid, xc, x_from, threshold=0.3, through=0.5):
    """Smallest x >= x_from whose column line crosses two separate bands of through-cracked columns."""
    nz = grid.shape[0]
    need = int(np.ceil(through * nz - 1e-9))
    cracked = (np.nan_to_num(grid) > threshold).sum(axis=0) >= need      # [row, column]
    for i in np.nonzero(xc >= x_from)[0]:
        col = cracked[:, i].astype(int)
        bands = int(np.sum(np.diff(np.concatenate(([0], col))) == 1))
        if bands >= 2:
            return float(xc[i])
    return None


def final_split_x(grid, xc, x_from, threshold=0.3, through=0.5):
    """Start of the last run of column lines crossing two or more bands that reaches the right
    face: where the branches that run to the edge split (None when one band reaches the edge)."""
    nz = grid.shape[0]
    need = int(np.ceil(through * nz - 1e-9))
    cracked = (np.nan_to_num(grid) > threshold).sum(axis=0) >= need
    nb = np.array([int(np.sum(np.diff(np.concatenate(([0], cracked[:, i].astype(int)))) == 1))
                   for i in range(len(xc))])
    i = len(xc) - 1
    while i >= 0 and nb[i] == 0:          # columns beyond the tips, if the crack stops short
        i -= 1
    if i < 0 or nb[i] < 2:
        return None
    while i > 0 and nb[i - 1] >= 2 and xc[i - 1] >= x_from:
        i -= 1
    return float(xc[i])


def bands_at(grid, xc, yc, x, threshold=0.3, through=0.5):
    """y of the centres of the through-cracked bands on the column line nearest x."""
    nz = grid.shape[0]
    need = int(np.ceil(through * nz - 1e-9))
    col = ((np.nan_to_num(grid) > threshold).sum(axis=0) >= need)[:, int(np.argmin(np.abs(xc - x)))]
    out, start = [], None
    for j, c in enumerate(list(col) + [False]):
        if c and start is None:
            start = j
        if not c and start is not None:
            out.append(float(0.5 * (yc[start] + yc[j - 1])))
            start = None
    return out


def window_speed(t, L, window):
    """Slope of a least-squares line through L(t) over a window centred on each sample."""
    v = np.full_like(t, np.nan)
    for k, tk in enumerate(t):
        m = np.abs(t - tk) <= 0.5 * window + 1e-12
        if m.sum() >= 3 and np.ptp(t[m]) > 0:
            v[k] = np.polyfit(t[m], L[m], 1)[0]
    return v


def read_reference(path):
    """t [s], speed [m/s] of a reference trace (CSV t_us,speed_m_s, '#' comments)."""
    d = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    return d[:, 0] * 1e-6, d[:, 1]


def mean_on(t, f, t0, t1):
    """Mean of the piecewise-linear f(t) over [t0, t1] (trapezoids on a fine grid)."""
    g = np.linspace(t0, t1, 2001)
    return float(np.trapz(np.interp(g, t, f), g) / (t1 - t0))


def measure(out, window_us=2.0, reference=None, compare=(10.0, 40.0)):
    out = pathlib.Path(out)
    tips = read_tips(out / "tips.txt")
    t = tips["v_t"]
    L = tips["c_tip[10]"]
    nbr = tips["c_tip[16]"]
    cR = float(tips["c_tip[18]"][-1])
    v = window_speed(t, L, window_us * 1e-6)
    started = np.nonzero(L > 0)[0]
    res = {"rayleigh_m_s": cR, "t_end_us": float(t[-1] * 1e6), "arc_end_mm": float(L[-1] * 1e3),
           "window_us": window_us, "tip_x_end_mm": float(tips["c_tip[1]"][-1] * 1e3),
           "jumps": int(tips["c_tip[15]"][-1]), "branches_end": int(nbr[-1]),
           "branch_points_end": int(tips["c_tip[17]"][-1]),
           "max_continuous_speed_m_s": float(np.max(tips["c_tip[11]"]))}
    res["t_init_us"] = float(t[started[0]] * 1e6) if len(started) else None
    br = np.nonzero(nbr >= 2)[0]
    res["t_branch_us"] = float(t[br[0]] * 1e6) if len(br) else None
    if len(started):
        i0 = started[0]
        i1 = br[0] if len(br) else len(t) - 1
        res["mean_speed_before_branch_m_s"] = float((L[i1] - L[i0]) / (t[i1] - t[i0])) if i1 > i0 else None
        vb = v[i0:i1 + 1]
        res["max_window_speed_before_branch_m_s"] = float(np.nanmax(vb)) if np.isfinite(vb).any() else None
        res["tip_x_at_branch_mm"] = float(tips["c_tip[1]"][i1] * 1e3) if len(br) else None
    t0, t1 = compare[0] * 1e-6, compare[1] * 1e-6
    res["compare_window_us"] = list(compare)
    res["mean_speed_window_m_s"] = float((np.interp(t1, t, L) - np.interp(t0, t, L)) / (t1 - t0)) \
        if t[-1] >= t1 else None
    res["reference"] = None
    refdata = None
    if reference is not None:
        rt, rv = read_reference(reference)
        refdata = (rt, rv)
        res["reference"] = pathlib.Path(reference).name
        res["reference_mean_speed_window_m_s"] = mean_on(rt, rv, t0, t1) if rt[-1] >= t1 else None
        res["reference_max_speed_m_s"] = float(rv.max())
    ref = read_dump(out / "dump.0.lammpstrj")
    fin = read_dump(out / "dump.final.lammpstrj")
    grid, xc, yc, dx = column_grid(ref, fin)
    res["dx_mm"] = dx * 1e3
    xs = split_x(grid, xc, 0.05)
    res["split_x_mm"] = xs * 1e3 if xs is not None else None
    xf = final_split_x(grid, xc, 0.05)
    res["final_split_x_mm"] = xf * 1e3 if xf is not None else None
    if xf is not None:
        k = np.nonzero(tips["c_tip[1]"] >= xf - 0.5 * dx)[0]
        res["t_tip_at_final_split_us"] = float(t[k[0]] * 1e6) if len(k) else None
        if len(k) and len(started) and t[k[0]] > t[started[0]] and t[-1] > t[k[0]]:
            ts, ti = t[k[0]], t[started[0]]
            res["mean_speed_before_final_split_m_s"] = float((L[k[0]] - L[started[0]]) / (ts - ti))
            res["mean_speed_after_final_split_m_s"] = float((L[-1] - L[k[0]]) / (t[-1] - ts))
    else:
        res["t_tip_at_final_split_us"] = None
    # where the crack bands cross the line 2 mm before the right face
    res["bands_y_near_right_edge_mm"] = [round(b * 1e3, 3) for b in bands_at(grid, xc, yc, xc[-1] - 0.002)]
    te = tips["c_tip[9]"][-1]
    res["t_edge_us"] = float(te * 1e6) if te >= 0 else None
    return res, (t, L, v, tips, grid, xc, yc, dx, refdata)


def figure(res, data, png, title=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t, L, v, tips, grid, xc, yc, dx, refdata = data
    fig, (a, b) = plt.subplots(2, 1, figsize=(7.5, 7.8), gridspec_kw={"height_ratios": [1.0, 1.25]})
    dmg = np.nanmean(grid, axis=0)
    ext = [(xc[0] - dx / 2) * 1e3, (xc[-1] + dx / 2) * 1e3, (yc[0] - dx / 2) * 1e3, (yc[-1] + dx / 2) * 1e3]
    im = a.imshow(dmg, origin="lower", extent=ext, cmap="viridis", vmin=0.0, vmax=max(0.5, float(np.nanmax(dmg))),
                  interpolation="nearest", aspect="equal")
    a.plot([ext[0], 50.0], [0.0, 0.0], color="white", lw=1.2, ls="--", label="notch (pre-cut)")
    if res.get("final_split_x_mm") is not None:
        a.axvline(res["final_split_x_mm"], color="tab:orange", lw=0.8, ls=":",
                  label=f"final split at x = {res['final_split_x_mm']:.1f} mm")
    a.set_xlabel("x [mm]")
    a.set_ylabel("y [mm]")
    a.set_title(title or f"damage at t = {res['t_end_us']:.1f} us, dx = {res['dx_mm']:.3g} mm", fontsize=10)
    a.legend(loc="upper left", fontsize=7, framealpha=0.6)
    cb = fig.colorbar(im, ax=a, fraction=0.025, pad=0.035)
    cb.set_label("damage (mean over the thickness)", fontsize=8)
    us = t * 1e6
    b.plot(us, tips["c_tip[11]"], ".", color="0.6", ms=3, label="continuous speed per sample (c_tip[11])")
    b.plot(us, v, "-", color="tab:blue", lw=1.5, label=f"this model: slope of arc length over {res['window_us']:g} us")
    if refdata is not None:
        b.plot(refdata[0] * 1e6, refdata[1], "s-", color="tab:purple", ms=3, lw=1.0,
               label="Ha & Bobaru 2010 Fig. 11(d), PD, delta 0.5 mm (third-party digitization)")
    b.axhline(res["rayleigh_m_s"], color="k", lw=1.0, label=f"Rayleigh speed c_R = {res['rayleigh_m_s']:.0f} m/s")
    if res.get("t_branch_us") is not None:
        b.axvline(res["t_branch_us"], color="tab:orange", ls="--", lw=1.2,
                  label=f"first side branch >= 2 horizons t = {res['t_branch_us']:.1f} us")
    if res.get("t_tip_at_final_split_us") is not None:
        b.axvline(res["t_tip_at_final_split_us"], color="tab:orange", ls=":", lw=1.2,
                  label=f"tip at the final split t = {res['t_tip_at_final_split_us']:.1f} us")
    if res.get("t_init_us") is not None:
        b.axvline(res["t_init_us"], color="tab:green", ls=":", lw=1.2, label=f"initiation t = {res['t_init_us']:.1f} us")
    b.set_xlabel("t [us]")
    b.set_ylabel("crack speed [m/s]")
    b.set_xlim(0, us[-1])
    b.set_ylim(0, 1.45 * res["rayleigh_m_s"])
    b2 = b.twinx()
    b2.plot(us, L * 1e3, color="tab:red", lw=0.8, alpha=0.7, label="arc length (right axis)")
    b2.set_ylabel("arc length of the main branch [mm]", color="tab:red")
    b2.set_ylim(0, 3.0 * max(50.0, L.max() * 1e3))
    h1, l1 = b.get_legend_handles_labels()
    h2, l2 = b2.get_legend_handles_labels()
    b.legend(h1 + h2, l1 + l2, loc="upper left", fontsize=6.5, framealpha=0.85, ncol=2)
    fig.tight_layout()
    fig.savefig(png, dpi=150)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", help="the deck's output folder (tips.txt, dump.0.lammpstrj, dump.final.lammpstrj)")
    ap.add_argument("--png", help="figure file (default OUT/branching.png)")
    ap.add_argument("--json", help="numbers file (default OUT/summary.json)")
    ap.add_argument("--window", type=float, default=2.0, help="speed fit window [us] (default 2)")
    ap.add_argument("--title", help="title of the damage panel")
    ap.add_argument("--reference", default=str(DEFAULT_REF),
                    help="reference speed trace, CSV t_us,speed_m_s (default: the digitized Ha & Bobaru 2010 Fig. 11(d))")
    ap.add_argument("--no-reference", action="store_true", help="no reference trace")
    ap.add_argument("--compare", type=float, nargs=2, default=(10.0, 40.0), metavar=("T0", "T1"),
                    help="window [us] of the mean speeds compared (default 10 40)")
    ap.add_argument("--no-figure", action="store_true", help="numbers only")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out)
    for f in ("tips.txt", "dump.0.lammpstrj", "dump.final.lammpstrj"):
        if not (out / f).is_file():
            ap.error(f"{out / f} missing: run the deck with -var out {out} first")
    if not a.window > 0:
        ap.error("--window must be positive")
    ref = None if a.no_reference else pathlib.Path(a.reference)
    if ref is not None and not ref.is_file():
        ap.error(f"--reference {ref}: no such file")
    if not a.compare[1] > a.compare[0]:
        ap.error("--compare T0 T1 needs T1 > T0")
    res, data = measure(out, a.window, ref, tuple(a.compare))
    pathlib.Path(a.json or out / "summary.json").write_text(json.dumps(res, indent=1) + "\n")
    for k, val in res.items():
        print(f"{k:36s} {val}")
    if not a.no_figure:
        png = a.png or out / "branching.png"
        figure(res, data, png, a.title)
        print(f"figure: {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
