"""Does the model converge to the paper's crack speed? The Kalthoff-Winkler reference (no
micro-cracks, peri/pmb/fast, 2 ranks, the deck's `energy yes`) at dx = 2 to 0.4 mm with m = 3.015
(the delta-convergence), and at m = 3.015, 4.02, 5.025 with the horizon fixed at 3.015 mm (the
m-convergence), extrapolated to dx -> 0.

    /usr/bin/python3 -m pericrack study convergence run    [--results DIR] [--levels NAME,...]
    /usr/bin/python3 -m pericrack study convergence report [--results DIR] [--page PAGE] [--out FOLDER]
    /usr/bin/python3 -m pericrack study convergence check-build   # after a plugin or deck change:
                                     # reruns CHECK_RUNS, as the micro-crack study's check-build

(DIR: default studies/convergence, the study's folder in the repository; a level is DIR/<name>/
reference, as `python3 -m pericrack run reference --dx DX --np 2 --jobs 1 --pair peri/pmb/fast
--var energy yes [--var horizon_ratio M] --results DIR/<name>` leaves it.)

Definitions (right crack; the left is its mirror image). The thresholds are those of the paper at
1 mm, fixed in millimetres at every level (THRESHOLD = 3.015 mm), so that the levels differ in the
model, not in the definition:
  initiation     first 4.35 us sample where the tip's in-plane distance from the notch tip exceeds
                 THRESHOLD
  edge           first sample where the tip is within THRESHOLD of a side column (the paper's edge)
  side           first sample where the tip is on the side column itself (x = 100 mm)
  speed, three lengths over (time - initiation), the crack's average speed the paper way:
    in-plane     the in-plane tip distance at the edge (the paper's definition: one horizon short)
    chord        the in-plane tip distance at the side (the straight line to x = 100 mm)
    path         the arc length of the main branch's polyline (compute crack/tip value 10, path.txt)
                 at the side, over (side - initiation)
  window         in-plane length difference between the 52.2 and 91.35 us samples over 39.15 us
  continuous     least-squares slope of the continuous length (value 13) over 52.2-91.4 us, every
                 path sample (pericrack.analysis.speed)
  angle          the tip chord's angle from the notch axis at min(edge, 91.35 us)
  G/G0           dissipated energy / (thickness x both cracks' continuous length) at 117.45 us, in
                 units of the model's G0 (pericrack.analysis.energy.release_rate)

Extrapolation (EXTRAPOLATION below): the three finest levels by the procedure of Celik et al.
(2008, J. Fluids Eng. 130, 078001; Roache's grid convergence index for non-uniform refinement):
the observed order p, the extrapolated value, and the fine level's GCI with safety factor 1.25.
The interval of the continuum value is the union of the finest value +- GCI and the extrapolated
value +- the finest level's resolution of the quantity (one spacing over the time or length it is
measured on; for a speed between two sampled events, initiation to edge or side, also one
4.35 us sample of the events' times). Oscillatory or stalled convergence, or an observed order
above P_MAX (a jump between levels, such as an event moving by one sample), gets no
extrapolation: its interval is the three finest values' range widened by that resolution. The levels are called
asymptotic when the finest triple and the next one both converge monotonically with orders within
a factor ASYMPTOTIC of each other. A least-squares fit a + b dx^p over the four finest levels is
shown beside it.
"""
import argparse
import json
import math
import pathlib

import numpy as np

from .. import ROOT
from ..analysis import energy as kw_energy
from ..analysis import metrics as crack_metrics
from ..analysis import results as kw_results
from ..analysis import speed as crack_speed
from ..analysis.metrics import WINDOW
from ..cases.kw import SAMPLE_US
from ..output import tables
from ..output.tables import markdown, replace_section
from ..cases import kw as kw_cases
from ..run import worker as kw_worker
from ..run.worker import run_cases
from . import builds as study_builds
from .microcrack import check_build

ARCHIVE = ROOT / "studies" / "convergence"
THRESHOLD = 3.015e-3
PAPER_SPEED = 1345.0
SAFETY = 1.25
ASYMPTOTIC = 1.5
P_MAX = 4.0                # a larger observed order is a jump between levels, not a convergence rate
PAGE_BLOCK = "convergence"
# (folder name, dx [m], horizon ratio m or None for the deck's 3.015)
DX_LEVELS = [("dx0.002", 0.002, None), ("dx0.0015", 0.0015, None), ("dx0.001", 0.001, None),
             ("dx0.00075", 0.00075, None), ("dx0.0005", 0.0005, None), ("dx0.0004", 0.0004, None)]
M_LEVELS = [("dx0.001", 0.001, None), ("m4.02-dx0.00075", 0.00075, "4.02"), ("m5.025-dx0.0006", 0.0006, "5.025")]
# (key, label, kind): kind t = a sample time, v = a speed, a = an angle, g = G/G0
QUANTITIES = [("init_us", "initiation [us]", "t"), ("edge_us", "edge [us]", "t"), ("side_us", "side [us]", "t"),
              ("v_inplane", "speed in-plane [m/s]", "v"), ("v_chord", "speed chord [m/s]", "v"),
              ("v_path", "speed path [m/s]", "v"), ("v_window", "speed 52.2-91.4 us [m/s]", "v"),
              ("v_continuous", "continuous speed [m/s]", "v"), ("angle", "angle [deg]", "a"),
              ("g_over_g0", "G/G0 at 117.45 us", "g")]
EXTRAPOLATED = ["v_inplane", "v_chord", "v_path", "v_window", "v_continuous", "angle", "g_over_g0"]
# check-build reruns this level (the cheapest) after a plugin or deck change
CHECK_RUNS = ("dx0.002/reference",)
# path-sample spacings of the sampling check [s]: every sample, the 1 mm path's 0.87 us, the paper's
SPACINGS = [None, 0.87e-6, 4.35e-6]


def deck_vars(ratio):
    return {"energy": "yes", **({"horizon_ratio": ratio} if ratio else {})}


def run(results=ARCHIVE, names=None, np_=2, echo=print):
    """Run the levels not finished (resumable; a finished one is reused, also under a plugin or
    deck that the study's builds.json records as giving its results)."""
    results = pathlib.Path(results)
    same = study_builds.load(results)
    deck = study_builds.canonical_deck(kw_cases.deck_hash(), study_builds.load_decks(results))
    for name, dx, ratio in dict.fromkeys(DX_LEVELS + M_LEVELS):
        if names and name not in names:
            continue
        run_cases(["reference"], dx=dx, results=results / name, np_=np_, jobs=1, pair="peri/pmb/fast",
                  deck_vars=deck_vars(ratio), echo=echo, deck=deck,
                  build=lambda: study_builds.canonical_build(kw_worker.build_id(), same),
                  canon=study_builds.recorded_canon(same))


def _at_or_before(t, y, t_at):
    k = np.nonzero(np.asarray(t) <= t_at * (1 + 1e-9))[0]
    return float(np.asarray(y)[k[-1]]) if len(k) else None


def resampled(path, spacing):
    """The path samples nearest to the multiples of spacing (all of them for None)."""
    t = np.asarray(path["t"])
    if spacing is None:
        return path
    want = np.arange(0.0, t[-1] + 0.5 * spacing, spacing)
    keep = sorted({int(np.argmin(np.abs(t - w))) for w in want})
    return {k: np.asarray(v)[keep] for k, v in path.items()}


def level(folder):
    """One level's numbers from its finished result folder (DIR/<name>/reference)."""
    folder = pathlib.Path(folder)
    f = folder / "result.json"
    # the result as the worker wrote it: its series and geometry (the path is read once, below)
    r = json.loads(f.read_text()) if f.exists() else {}
    if r.get("status") != "ok":
        raise SystemExit(f"{folder}: no finished reference result")
    dx = r["params"]["dx"]
    horizon, plate_x = kw_results.plate_geometry(r)
    s, seed = r["series"], r["seeds"]["R"]
    pm = crack_metrics.paper_metrics(s["time"], s["R_tx"], s["R_ty"], seed, THRESHOLD, plate_x)
    side = crack_metrics.paper_metrics(s["time"], s["R_tx"], s["R_ty"], seed, THRESHOLD, plate_x,
                                       edge_distance=0.5 * dx)
    path = crack_speed.load_path(folder / "path.txt", "tipR")
    t_i, t_s = pm["initiation_time"], side["edge_time"]
    arc = None if t_s is None else _at_or_before(path["t"], path["arc"], t_s)
    cont = {sp: crack_speed.speed_metrics(resampled(path, sp), dx, WINDOW, advance=5 * dx,
                                          initiation=horizon)["window_speed"] for sp in SPACINGS}
    g = kw_energy.release_rate(folder / "budget.txt", folder / "log.lammps", dx)
    us = lambda v: None if v is None else v * 1e6   # noqa: E731
    duration = None if t_s is None or t_i is None else t_s - t_i
    return {"name": folder.parent.name, "dx": dx, "m": horizon / dx, "delta": horizon, "natoms": r["natoms"],
            "dt": r["dt"], "ranks": r["nranks"], "wall": r["wall_s"], "mem": r["peak_rss_mb_per_rank"],
            "init_us": us(t_i), "edge_us": us(pm["edge_time"]), "side_us": us(t_s),
            "v_inplane": pm["average_speed"], "v_chord": side["average_speed"],
            "v_path": None if arc is None or not duration else arc / duration,
            "v_window": pm["window_speed"], "v_continuous": cont[None],
            "v_continuous_087": cont[0.87e-6], "v_continuous_435": cont[4.35e-6],
            "path_spacing_us": float(np.median(np.diff(path["t"]))) * 1e6,
            "angle": pm["angle_deg"], "g_over_g0": g["g_over_g0"][-1], "arc_side_mm": None if arc is None else arc * 1e3,
            "chord_side_mm": None if side["length_at_edge"] is None else side["length_at_edge"] * 1e3,
            "inplane_edge_mm": None if pm["length_at_edge"] is None else pm["length_at_edge"] * 1e3,
            "resolution": {"v_inplane": _res(dx, pm["edge_time"], t_i, pm["average_speed"]),
                           "v_chord": _res(dx, t_s, t_i, side["average_speed"]),
                           "v_path": _res(dx, t_s, t_i, None if arc is None or not duration else arc / duration),
                           "v_window": dx / (WINDOW[1] - WINDOW[0]),
                           "v_continuous": dx / (WINDOW[1] - WINDOW[0]),
                           "angle": None if not pm["length_at_edge"] else math.degrees(dx / pm["length_at_edge"]),
                           "g_over_g0": 0.0}}


def _res(dx, t1, t0, v):
    """The resolution of a speed v = length / (t1 - t0) between two sampled events: one spacing
    of length, and one 4.35 us sample of the event times (an event is only known to lie within
    the sample before the one that first shows it)."""
    if t1 is None or t0 is None or t1 <= t0 or v is None:
        return None
    return dx / (t1 - t0) + v * SAMPLE_US * 1e-6 / (t1 - t0)


def load(results=ARCHIVE, levels=DX_LEVELS):
    """The finished levels, coarsest first (missing ones skipped)."""
    out = []
    for name, _, _ in levels:
        f = pathlib.Path(results) / name / "reference"
        if (f / "result.json").exists():
            out.append(level(f))
    return out


def observed_order(h, phi, iterations=200):
    """Celik et al. (2008): the observed order p, the sign s of e32/e21 (1 monotone, -1
    oscillatory) and the extrapolated value of three levels h1 < h2 < h3 with values phi1..3;
    (None, s, None) where the differences vanish or the iteration has no solution."""
    (h1, h2, h3), (f1, f2, f3) = h, phi
    r21, r32 = h2 / h1, h3 / h2
    e21, e32 = f2 - f1, f3 - f2
    if e21 == 0.0 or e32 == 0.0:
        return None, 0, None
    s = 1 if e32 / e21 > 0 else -1
    p = 1.0
    for _ in range(iterations):
        a, b = r21 ** p - s, r32 ** p - s
        if a <= 0.0 or b <= 0.0:
            return None, s, None
        p_new = abs(math.log(abs(e32 / e21)) + math.log(a / b)) / math.log(r21)
        if abs(p_new - p) < 1e-10:
            break
        p = p_new
    else:
        return None, s, None
    if p < 1e-6:
        return None, s, None
    ext = (r21 ** p * f1 - f2) / (r21 ** p - 1.0)
    return p, s, ext


def extrapolate(rows, key):
    """The continuum estimate of rows[key] (rows coarsest first, the last three finest)."""
    pts = [(r["dx"], r[key], r["resolution"][key]) for r in rows if r[key] is not None]
    if len(pts) < 3:
        return None
    pts.sort()
    (h1, f1, u1), (h2, f2, _), (h3, f3, _) = pts[:3]
    u1 = u1 or 0.0
    p, s, ext = observed_order((h1, h2, h3), (f1, f2, f3))
    out = {"key": key, "levels": [h1, h2, h3], "values": [f1, f2, f3], "p": p, "monotone": s > 0, "finest": f1,
           "resolution": u1}
    if p is not None and s > 0 and p <= P_MAX:
        gci = SAFETY * abs((f1 - f2) / f1) / ((h2 / h1) ** p - 1.0) if f1 else 0.0
        out.update(ext=ext, gci=gci, lo=min(f1 - gci * abs(f1), ext - u1), hi=max(f1 + gci * abs(f1), ext + u1))
    else:
        out.update(ext=None, gci=None, lo=min(f1, f2, f3) - u1, hi=max(f1, f2, f3) + u1)
    if len(pts) >= 4:
        (g2, v2, _), (g3, v3, _), (g4, v4, _) = pts[1:4]
        p2, s2, _ = observed_order((g2, g3, g4), (v2, v3, v4))
        out["p_next"] = p2
        out["asymptotic"] = bool(p is not None and p2 is not None and s > 0 and s2 > 0 and max(p, p2) <= P_MAX
                                 and max(p, p2) <= ASYMPTOTIC * min(p, p2))
        out["fit"] = power_fit([q[0] for q in pts[:4]], [q[1] for q in pts[:4]])
    else:
        out["p_next"], out["asymptotic"], out["fit"] = None, False, None
    return out


def power_fit(h, phi):
    """Least-squares a + b h^p (p in 0.1..8) through the levels: (a, b, p) or None."""
    from scipy.optimize import curve_fit
    h, phi = np.asarray(h, float), np.asarray(phi, float)
    scale = h.max()
    try:
        (a, b, p), _ = curve_fit(lambda x, a, b, p: a + b * (x / scale) ** p, h, phi,
                                 p0=(phi[np.argmin(h)], phi[np.argmax(h)] - phi[np.argmin(h)], 1.0),
                                 bounds=([-np.inf, -np.inf, 0.1], [np.inf, np.inf, 8.0]), maxfev=20000)
    except (RuntimeError, ValueError):
        return None
    return {"a": float(a), "b": float(b) / scale ** p, "p": float(p), "inside": bool(0.11 < p < 7.9)}


def _fmt(v, kind):
    if v is None:
        return "not reached" if kind == "t" else "-"
    return format(v, {"t": ".2f", "v": ".0f", "a": ".1f", "g": ".3f"}[kind])


def level_table(rows, label):
    head = [label, "m" if label.startswith("dx") else "dx", "delta [mm]", "points", "dt [s]", "wall [s]", "MB/rank"] + [q[1] for q in QUANTITIES]
    cells = [[f"{r['dx'] * 1e3:g}" if label.startswith("dx") else f"{r['m']:.4g}",
              f"{r['m']:.4g}" if label.startswith("dx") else f"{r['dx'] * 1e3:g} mm",
              f"{r['delta'] * 1e3:.4g}", r["natoms"], f"{r['dt']:.3g}", f"{r['wall']:.0f}", f"{r['mem']:.0f}"]
             + [_fmt(r[k], kind) for k, _, kind in QUANTITIES] for r in rows]
    return "\n".join(markdown(head, cells))


def lengths_table(rows):
    head = ["dx [mm]", "initiation [us]", "edge [us]", "in-plane at the edge [mm]", "side [us]",
            "chord at the side [mm]", "path arc at the side [mm]", "speed in-plane [m/s]", "speed chord [m/s]",
            "speed path [m/s]", "length the paper's 1345 m/s needs over (side - initiation) [mm]"]
    cells = [[f"{r['dx'] * 1e3:g}", _fmt(r["init_us"], "t"), _fmt(r["edge_us"], "t"),
              _fmt(r["inplane_edge_mm"], "a"), _fmt(r["side_us"], "t"), _fmt(r["chord_side_mm"], "a"),
              _fmt(r["arc_side_mm"], "a"), _fmt(r["v_inplane"], "v"), _fmt(r["v_chord"], "v"), _fmt(r["v_path"], "v"),
              "-" if r["side_us"] is None or r["init_us"] is None else
              f"{PAPER_SPEED * (r['side_us'] - r['init_us']) * 1e-3:.1f}"] for r in rows]
    return "\n".join(markdown(head, cells))


def sampling_table(rows):
    head = ["dx [mm]", "path samples every [us]", "continuous speed, every sample [m/s]", "every 0.87 us [m/s]",
            "every 4.35 us [m/s]", "speed 52.2-91.4 us from the 4.35 us tips [m/s]"]
    cells = [[f"{r['dx'] * 1e3:g}", f"{r['path_spacing_us']:.3g}", _fmt(r["v_continuous"], "v"),
              _fmt(r["v_continuous_087"], "v"), _fmt(r["v_continuous_435"], "v"), _fmt(r["v_window"], "v")]
             for r in rows]
    return "\n".join(markdown(head, cells))


def extrapolation_table(ex):
    label = {k: l for k, l, _ in QUANTITIES}
    kind = {k: c for k, _, c in QUANTITIES}
    first = next((e for e in ex.values() if e), None)
    levels = "the three finest levels" if first is None else " / ".join(f"{h * 1e3:g}" for h in first["levels"]) + " mm"
    head = ["quantity", levels, "order p (finest triple)", "p (next triple)", "monotone",
            "asymptotic", "extrapolated dx -> 0", "GCI of the finest", "interval", "fit a + b dx^p: a (p)",
            "paper's 1345 m/s inside"]
    cells = []
    for k in EXTRAPOLATED:
        e = ex.get(k)
        if e is None:
            cells.append([label[k]] + ["-"] * (len(head) - 1))
            continue
        f = lambda v: _fmt(v, kind[k])   # noqa: E731
        inside = "-" if kind[k] != "v" else ("yes" if e["lo"] <= PAPER_SPEED <= e["hi"] else "no")
        fit = e["fit"]
        cells.append([label[k], " / ".join(f(v) for v in e["values"]),
                      "-" if e["p"] is None else f"{e['p']:.2f}", "-" if e["p_next"] is None else f"{e['p_next']:.2f}",
                      "yes" if e["monotone"] else "no", "yes" if e["asymptotic"] else "no",
                      ("none (not monotone)" if not e["monotone"] else "none (p above 4: a jump)")
                      if e["ext"] is None else f(e["ext"]),
                      "-" if e["gci"] is None else f"{100 * e['gci']:.1f} %", f"[{f(e['lo'])}, {f(e['hi'])}]",
                      "-" if fit is None else (f"{f(fit['a'])} ({fit['p']:.2f})" if fit["inside"] else
                                               f"none (p at its bound {fit['p']:.2g})"), inside])
    return "\n".join(markdown(head, cells))


def summary(ex):
    """Sentences of the extrapolation, one per speed definition."""
    out = []
    names = {"v_inplane": "in-plane length one horizon from the edge (the paper's definition)",
             "v_chord": "chord to the side", "v_path": "path to the side", "v_window": "52.2-91.4 us window",
             "v_continuous": "continuous path speed"}
    for k, n in names.items():
        e = ex.get(k)
        if e is None:
            continue
        where = "inside" if e["lo"] <= PAPER_SPEED <= e["hi"] else ("above" if PAPER_SPEED > e["hi"] else "below")
        est = (f"extrapolates to {e['ext']:.0f} m/s (order {e['p']:.2f})" if e["ext"] is not None
               else "has no extrapolation (the finest three levels do not converge monotonically)" if not e["monotone"]
               else f"has no extrapolation (its observed order {e['p']:.1f} is a jump between levels, not a rate)")
        out.append(f"- {n}: {est}, interval [{e['lo']:.0f}, {e['hi']:.0f}] m/s; the paper's {PAPER_SPEED:.0f} m/s "
                   f"is {where} it; the levels are {'' if e['asymptotic'] else 'not '}in the asymptotic range.")
    return "\n".join(out)


def plot(rows, mrows, ex, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(2, 3, figsize=(15, 8.5))
    speeds = [k for k, _, kind in QUANTITIES if kind == "v"]
    label = {k: l for k, l, _ in QUANTITIES}
    ax = axs[0, 0]
    for k in speeds:
        pts = [(r["dx"] * 1e3, r[k]) for r in rows if r[k] is not None]
        line, = ax.plot(*zip(*pts), "o-", ms=4, label=label[k])
        e = ex.get(k)
        if e:
            mid = e["ext"] if e["ext"] is not None else 0.5 * (e["lo"] + e["hi"])
            ax.errorbar([0.0], [mid], yerr=[[mid - e["lo"]], [e["hi"] - mid]], color=line.get_color(), capsize=3,
                        fmt="s" if e["ext"] is not None else "x")
    ax.axhline(PAPER_SPEED, color="k", ls="--", lw=0.8, label="paper 1345 m/s")
    ax.set_xlabel("dx [mm] (m = 3.015); at 0: the continuum interval (x: no extrapolation)")
    ax.set_ylabel("speed [m/s]")
    ax.legend(fontsize=6)
    for ax, k in ((axs[0, 1], "angle"), (axs[0, 2], "g_over_g0")):
        pts = [(r["dx"] * 1e3, r[k]) for r in rows if r[k] is not None]
        ax.plot(*zip(*pts), "o-", ms=4)
        e = ex.get(k)
        if e:
            mid = e["ext"] if e["ext"] is not None else 0.5 * (e["lo"] + e["hi"])
            ax.errorbar([0.0], [mid], yerr=[[mid - e["lo"]], [e["hi"] - mid]], capsize=3,
                        fmt="s" if e["ext"] is not None else "x")
        ax.set_xlabel("dx [mm]; at 0: the continuum interval (x: no extrapolation)")
        ax.set_ylabel(label[k])
    ax = axs[1, 0]
    for k in speeds:
        pts = [(r["m"], r[k]) for r in mrows if r[k] is not None]
        if pts:
            ax.plot(*zip(*pts), "o-", ms=4, label=label[k])
    ax.axhline(PAPER_SPEED, color="k", ls="--", lw=0.8)
    ax.set_xlabel("m = delta / dx (delta = 3.015 mm)")
    ax.set_ylabel("speed [m/s]")
    ax.legend(fontsize=6)
    ax = axs[1, 1]
    fine = rows[-1]
    for k in speeds:
        pts = [(r["wall"], 100 * abs(r[k] - fine[k]) / fine[k]) for r in rows[:-1]
               if r[k] is not None and fine[k] and r[k] != fine[k]]
        if pts:
            ax.plot(*zip(*pts), "o-", ms=4, label=label[k])
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the level [s] (2 ranks)")
    ax.set_ylabel(f"|difference| from {fine['dx'] * 1e3:g} mm [%]")
    ax.legend(fontsize=6)
    ax = axs[1, 2]
    for rs, lab in ((rows, "m = 3.015"), (mrows, "delta = 3.015 mm")):
        ax.plot([r["natoms"] for r in rs], [r["mem"] for r in rs], "o-", ms=4, label=lab)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("points")
    ax.set_ylabel("peak MB per rank")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report(results=ARCHIVE, out=None, page=None, echo=print):
    rows, mrows = load(results, DX_LEVELS), load(results, M_LEVELS)
    if not rows:
        raise SystemExit(f"{results}: no finished level")
    ex = {k: extrapolate(rows, k) for k in EXTRAPOLATED}
    md = ("Delta-convergence (m = 3.015), right crack; thresholds fixed at 3.015 mm:\n\n" + level_table(rows, "dx [mm]")
          + "\n\nm-convergence (delta = 3.015 mm), right crack:\n\n" + level_table(mrows, "m")
          + "\n\nThe speed with three crack lengths:\n\n" + lengths_table(rows)
          + "\n\nExtrapolation to dx -> 0 (the three finest levels; interval as in the module's docstring):\n\n"
          + extrapolation_table(ex) + "\n\n" + summary(ex)
          + "\n\nThe continuous path speed against the path's sampling:\n\n" + sampling_table(rows) + "\n")
    if out:
        out = pathlib.Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "convergence.md").write_text(md)
        keys = ["name", "dx", "m", "delta", "natoms", "dt", "ranks", "wall", "mem"] + [k for k, _, _ in QUANTITIES] + [
            "v_continuous_087", "v_continuous_435", "arc_side_mm", "chord_side_mm", "inplane_edge_mm"]
        tables.write_csv(out / "convergence.csv", keys, rows + [r for r in mrows if r not in rows])
        plot(rows, mrows, ex, out / "convergence.png")
    if page:
        replace_section(page, f"<!-- begin: {PAGE_BLOCK} (python3 -m pericrack study convergence report) -->",
                        f"<!-- end: {PAGE_BLOCK} -->", md)
    echo(md)
    return rows, mrows, ex


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m pericrack study convergence", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("run", help="run the levels not finished")
    p.add_argument("--results", default=str(ARCHIVE))
    p.add_argument("--levels", help="comma-separated folder names (default: all)")
    p.add_argument("--np", dest="np_", type=int, default=2)
    q = sub.add_parser("report", help="tables, extrapolation and figure of the finished levels")
    q.add_argument("--results", default=str(ARCHIVE))
    q.add_argument("--out", default=str(ROOT / "docs" / "figures" / "convergence"))
    q.add_argument("--page", help="also write the tables into this page, between its convergence markers")
    c = sub.add_parser("check-build", help="rerun the 2 mm level: does the current plugin and deck give its result?")
    c.add_argument("--results", default=str(ARCHIVE))
    c.add_argument("--np", dest="np_", type=int, default=2)
    a = ap.parse_args(argv)
    if a.cmd == "check-build":
        raise SystemExit(0 if check_build(pathlib.Path(a.results), CHECK_RUNS, a.np_) else 1)
    if a.cmd == "run":
        run(a.results, a.levels.split(",") if a.levels else None, a.np_)
    else:
        report(a.results, a.out, a.page)


if __name__ == "__main__":
    main()
