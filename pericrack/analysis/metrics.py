"""Crack metrics of the paper from a crack-tip time series (compute crack/tip output), defined two
ways side by side: the paper's way (in-plane, horizon-based; `paper_metrics`) and the project's
way (the compute's own 3-D values; `metrics`).

Input: a CSV file with a header line, a LAMMPS `fix ave/time` file (its last '#' line names the
columns; `--tip ID` picks compute ID's columns c_ID[1..9], e.g. tipR in the Kalthoff-Winkler
deck's tips.txt), or a `fix print` file (no names: give --columns). Times in seconds (SI),
lengths in m. All events are sample times of the series (None when not in the series).

Paper definitions (`paper_metrics`; the paper samples every 50 steps = 4.35 us
and quotes sample times rounded to 0.1 us: its 91.4 us is the sample at 91.35 us). With seed S =
(sx, sy) the notch tip, tip T_k = (x_k, y_k) the reported tip at sample k (its z is ignored):
  in-plane length   l_k = |T_k - S| in the x-y plane
  initiation_time   first sample with l_k > horizon
  edge_time         first sample with the tip within `edge_distance` (default: one horizon; the
                    project's 1.5 dx is an option) of a side boundary: x_k >= xhi - edge_distance
                    or x_k <= xlo + edge_distance (xlo, xhi = the outermost particle columns of
                    the plate, --side)
  average_speed     l at the edge sample / (edge_time - initiation_time)
  window_speed      (l_k1 - l_k0) / (t_k1 - t_k0) with k0 = the first sample at or after t0 and
                    k1 = the last sample at or before t1 of the window (default 52.2-91.4 us: the
                    paper's samples 52.2 and 91.35 us); no interpolation
  speed             tip speed at sample k >= 1: |T_k - T_(k-1)| (in-plane) / (t_k - t_(k-1)); 0 at k=0
  max_speed_time_window, max_speed_window   first sample of the largest speed among k0..k1
                    (max_speed_times_window: every sample at that speed, to 1e-9 relative)
  max_speed_time, max_speed                 the same over the whole series (max_speed_times)
  angle_deg, angle_time   angle between S->T_k and the notch axis (default (0, -1): -y, the
                    Kalthoff-Winkler notch) at the last sample at or before min(edge_time, t1)
"At or before" / "at or after" allow 1e-6 of the sample interval for round-off of the times.

Project definitions (`metrics`, reported beside the paper's):
  initiation_time   first time the length exceeds --init-length (the compute's 3-D seed-to-tip
                    length; the driver takes the compute's own initiation time, length > horizon)
  edge_time         the first non-negative value of a 'tedge' column (compute crack/tip c_ID[9]:
                    tip within its `edge` distance, 1.5 dx by default, of an x or y face), else the
                    first time the length reaches --edge-length when given
  average_speed     (L(t1) - L(t0)) / (t1 - t0) over the window, L linearly interpolated; L is the
                    path length when a 'path' column exists (compute crack/tip c_ID[5]), else the
                    straight 3-D length
  mean_speed        mean of the speed samples inside the window (when a speed column exists)
  max_speed, max_speed_time   largest speed sample and the first time it occurs (speed
                    column: the compute's 3-D tip speed, else backward differences of L)
  angle (crack_angle) as above, at min(the project edge time, t1)

Band angle (`band_angle`): from a damage map (the driver's
damage_91.4us.npz: reference positions x0, run damage at 91.35 us), the particles with run damage
>= d_min (default 0.3) in the crack's half-plane (x beyond the seed's x on the crack's side, y
below the seed's y), projected on x-y; the total-least-squares line through them (their principal
axis); the angle between that line, oriented away from the seed, and the notch axis (0, -1).
Over d_min = 0.2-0.5 it moves by 0.3-0.7 deg at 0.5-1 mm (docs/accuracy.md).

Importable: load_series(), metrics(), paper_metrics(), crack_angle(), band_angle(), plot();
CLI: python3 -m pericrack metrics FILE [options] (both definitions when --horizon and --side are given)."""
import argparse
import json
import math
import sys

import numpy as np

from .files import read_columns

WINDOW = (52.2e-6, 91.4e-6)
ALIASES = {
    "time": ["time", "v_time", "t", "v_t"],
    "tx": ["tx", "v_tx", "c_tip[1]"],
    "ty": ["ty", "v_ty", "c_tip[2]"],
    "length": ["length", "len", "v_length", "v_len", "c_tip[4]"],
    "path": ["path", "v_path", "c_tip[5]"],
    "speed": ["speed", "v_speed", "c_tip[6]"],
    "tinit": ["tinit", "v_tinit", "c_tip[8]"],
    "tedge": ["tedge", "v_tedge", "c_tip[9]"],
    "step": ["step", "timestep"],
}


def _pick(names, want, given, tip="tip"):
    """Index of a column: given (name or 1-based number) or by the aliases of `want` (the compute
    columns c_tip[k] read as c_<tip>[k])."""
    if given is not None:
        if str(given).isdigit():
            return int(given) - 1
        if names is None or given not in names:
            raise ValueError(f"column '{given}' not found (columns: {names})")
        return names.index(given)
    if names is None:
        return None
    low = [n.lower() for n in names]
    for a in ALIASES[want]:
        a = a.replace("c_tip[", f"c_{tip.lower()}[")
        if a in low:
            return low.index(a)
    return None


def load_series(path, columns=None, time=None, length=None, path_col=None, speed=None, tedge=None,
                dt=None, tip="tip"):
    """Read a series; returns a dict of numpy arrays with keys time, length and, when present,
    tx, ty (tip position), path, speed, tedge. columns: names for a file without a header (e.g.
    fix print output). tip: the compute ID whose columns c_ID[k] are read (default 'tip').
    Without a time column, time = step * dt."""
    names, data = read_columns(path)
    if columns is not None:
        names = list(columns)
    if names is not None and len(names) != data.shape[1]:
        raise ValueError(f"{path}: {data.shape[1]} columns but {len(names)} names")
    out = {}
    for key, given in (("time", time), ("length", length), ("path", path_col), ("speed", speed),
                       ("tedge", tedge), ("tinit", None), ("tx", None), ("ty", None), ("step", None)):
        k = _pick(names, key, given, tip)
        if k is not None:
            out[key] = data[:, k]
    if "time" not in out:
        if dt is None or "step" not in out:
            raise ValueError(f"{path}: no time column (name one, or give dt with a step column)")
        out["time"] = out["step"] * dt
    if "length" not in out:
        found = tip_ids(names)
        hint = (f" of compute {tip}; the file has compute(s) {', '.join(found)}: give --tip ID" if found else "")
        raise ValueError(f"{path}: no length column{hint}")
    return out


def tip_ids(names):
    """The compute IDs whose crack/tip length column c_ID[4] a file holds, in order."""
    import re
    return [m.group(1) for n in (names or []) for m in [re.fullmatch(r"c_(\w+)\[4\]", n)] if m]


def _interp(t, y, x):
    return float(np.interp(x, t, y))


def metrics(time, length, speed=None, path=None, tedge=None, init_length=0.0, edge_length=None,
            window=WINDOW):
    """The paper's crack metrics from a series (see the module docstring)."""
    t = np.asarray(time, float)
    order = np.argsort(t, kind="stable")
    t = t[order]
    L = np.asarray(length, float)[order]
    res = {}
    above = np.nonzero(L > init_length)[0]
    res["initiation_time"] = float(t[above[0]]) if len(above) else None

    res["edge_time"] = None
    if tedge is not None:
        te = np.asarray(tedge, float)[order]
        hit = np.nonzero(te >= 0)[0]
        if len(hit):
            res["edge_time"] = float(te[hit[0]])
    elif edge_length is not None:
        hit = np.nonzero(L >= edge_length)[0]
        if len(hit):
            res["edge_time"] = float(t[hit[0]])

    Lp = np.asarray(path, float)[order] if path is not None else L
    t0, t1 = window
    if t1 <= t0:
        raise ValueError("window must have t0 < t1")
    if t0 >= t[0] and t1 <= t[-1]:
        res["average_speed"] = (_interp(t, Lp, t1) - _interp(t, Lp, t0)) / (t1 - t0)
    else:
        res["average_speed"] = None     # the window is not covered by the series
    if speed is not None:
        v = np.asarray(speed, float)[order]
        inside = (t >= t0) & (t <= t1)
        res["mean_speed"] = float(v[inside].mean()) if inside.any() else None
    else:
        v = np.zeros_like(Lp)
        dtv = np.diff(t)
        v[1:] = np.where(dtv > 0, np.diff(Lp) / np.where(dtv > 0, dtv, 1.0), 0.0)
        res["mean_speed"] = None
    # the first sample at the maximum, to a relative 1e-9: round-off must not pick a later plateau
    k = int(np.argmax(v >= v.max() - 1e-9 * abs(v.max())))
    res["max_speed"] = float(v[k])
    res["max_speed_time"] = float(t[k])
    res["window"] = [t0, t1]
    return res


def _tol(t):
    """Round-off allowance for "at or before" / "at or after": 1e-6 of the median sample interval."""
    d = np.diff(t)
    d = d[d > 0]
    return 1e-6 * float(np.median(d)) if len(d) else 0.0


def sample_at_or_before(time, t_at):
    """Index of the last sample at or before t_at (None when every sample is later)."""
    t = np.asarray(time, float)
    k = np.nonzero(t <= t_at + _tol(t))[0]
    return int(k[-1]) if len(k) else None


def sample_at_or_after(time, t_at):
    """Index of the first sample at or after t_at (None when every sample is earlier)."""
    t = np.asarray(time, float)
    k = np.nonzero(t >= t_at - _tol(t))[0]
    return int(k[0]) if len(k) else None


def crack_angle(time, tx, ty, seed, t_at, axis=(0.0, -1.0)):
    """Angle [deg] between the seed-to-tip line and `axis` (x-y plane) at the last sample at or
    before t_at; returns (angle, that sample's time), (None, time) when the tip is at the seed,
    (None, None) when no sample is that early."""
    k = sample_at_or_before(time, t_at)
    if k is None:
        return None, None
    vx, vy = float(tx[k]) - seed[0], float(ty[k]) - seed[1]
    tk = float(np.asarray(time, float)[k])
    if vx == 0.0 and vy == 0.0:
        return None, tk
    ax, ay = axis
    return math.degrees(math.atan2(abs(vx * ay - vy * ax), vx * ax + vy * ay)), tk


def band_angle(x0, damage, seed, side, d_min=0.3, axis=(0.0, -1.0)):
    """Angle [deg] of the damaged crack band (module docstring) against `axis`: particles of
    reference positions x0 (N x 2 or N x 3) with damage >= d_min, (x - seed x) * side > 0 (side
    +1: the crack runs to +x, -1: to -x) and y < seed y; the principal axis of their x-y
    positions, oriented away from the seed. Returns (angle, number of particles), (None, n) when
    fewer than 3 particles qualify."""
    p = np.asarray(x0, float)[:, :2]
    d = np.asarray(damage, float)
    sel = (d >= d_min) & ((p[:, 0] - seed[0]) * side > 0) & (p[:, 1] < seed[1])
    q = p[sel]
    if len(q) < 3:
        return None, int(len(q))
    c = q.mean(axis=0)
    u = np.linalg.svd(q - c, full_matrices=False)[2][0]
    if np.dot(u, c - np.asarray(seed[:2], float)) < 0:
        u = -u
    cosang = float(np.clip(np.dot(u, np.asarray(axis, float)) / math.hypot(*axis), -1.0, 1.0))
    return math.degrees(math.acos(cosang)), int(len(q))


def paper_metrics(time, tx, ty, seed, horizon, side, window=WINDOW, edge_distance=None,
                  axis=(0.0, -1.0)):
    """The metrics defined the paper's way (module docstring): in-plane tip distance from the
    seed, initiation beyond one horizon, edge within edge_distance (default one horizon) of the
    side boundaries side = (xlo, xhi), average speed = in-plane length at the edge over
    (edge - initiation), the window difference between the paper's samples, times of the
    maximum in-plane tip speed in the window and over the series, angle at min(edge, t1)."""
    t = np.asarray(time, float)
    order = np.argsort(t, kind="stable")
    t = t[order]
    x = np.asarray(tx, float)[order]
    y = np.asarray(ty, float)[order]
    t0, t1 = window
    if t1 <= t0:
        raise ValueError("window must have t0 < t1")
    ed = horizon if edge_distance is None else edge_distance
    lip = np.hypot(x - seed[0], y - seed[1])
    res = {"horizon": horizon, "edge_distance": ed, "window": [t0, t1]}

    k = np.nonzero(lip > horizon)[0]
    ki = int(k[0]) if len(k) else None
    res["initiation_time"] = float(t[ki]) if ki is not None else None
    k = np.nonzero((x >= side[1] - ed) | (x <= side[0] + ed))[0]
    ke = int(k[0]) if len(k) else None
    res["edge_time"] = float(t[ke]) if ke is not None else None
    res["length_at_edge"] = float(lip[ke]) if ke is not None else None
    res["average_speed"] = (float(lip[ke]) / (t[ke] - t[ki])
                            if ke is not None and ki is not None and t[ke] > t[ki] else None)

    k0, k1 = sample_at_or_after(t, t0), sample_at_or_before(t, t1)
    inside = k0 is not None and k1 is not None and k1 > k0
    res["window_samples"] = [float(t[k0]), float(t[k1])] if inside else None
    res["window_speed"] = float((lip[k1] - lip[k0]) / (t[k1] - t[k0])) if inside else None

    v = np.zeros_like(t)
    dt = np.diff(t)
    v[1:] = np.hypot(np.diff(x), np.diff(y)) / np.where(dt > 0, dt, np.inf)
    res["speed"] = v.tolist()

    def first_max(lo, hi):
        # ties (to 1e-9 relative) are common: lattice tips move by the same few offsets
        seg = v[lo:hi + 1]
        at = lo + np.nonzero(seg >= seg.max() - 1e-9 * abs(seg.max()))[0]
        return float(v[at[0]]), float(t[at[0]]), [float(t[j]) for j in at]
    if inside:
        res["max_speed_window"], res["max_speed_time_window"], res["max_speed_times_window"] = first_max(k0, k1)
    else:
        res["max_speed_window"] = res["max_speed_time_window"] = res["max_speed_times_window"] = None
    res["max_speed"], res["max_speed_time"], res["max_speed_times"] = first_max(0, len(t) - 1)
    if res["max_speed"] == 0.0:
        res["max_speed_time"], res["max_speed_times"] = None, []

    t_ang = min(res["edge_time"], t1) if res["edge_time"] is not None else t1
    res["angle_deg"], res["angle_time"] = crack_angle(t, x, y, seed, t_ang, axis)
    return res


def plot(series, out, res=None, time_scale=1e6, length_scale=1e3):
    """Length and speed against time (two panels) into the image file `out` (Agg backend)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    t = np.asarray(series["time"]) * time_scale
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
    a1.plot(t, np.asarray(series["length"]) * length_scale, label="length")
    if "path" in series:
        a1.plot(t, np.asarray(series["path"]) * length_scale, "--", label="path")
    a1.set_ylabel("crack length [mm]")
    a1.legend()
    if "speed" in series:
        a2.plot(t, series["speed"], label="speed")
    a2.set_ylabel("tip speed [m/s]")
    a2.set_xlabel("time [us]")
    if res:
        for ax in (a1, a2):
            ax.axvspan(res["window"][0] * time_scale, res["window"][1] * time_scale, alpha=0.15)
            if res.get("initiation_time") is not None:
                ax.axvline(res["initiation_time"] * time_scale, color="g", lw=0.8)
            if res.get("edge_time") is not None:
                ax.axvline(res["edge_time"] * time_scale, color="r", lw=0.8)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--columns", help="comma-separated names of a file without a header")
    ap.add_argument("--tip", help="compute ID whose columns c_ID[k] are read (default: every crack/tip "
                                  "compute the file holds, e.g. tipL and tipR of the Kalthoff-Winkler deck's "
                                  "tips.txt, else tip)")
    ap.add_argument("--time", help="time column (name or 1-based number)")
    ap.add_argument("--length", help="length column")
    ap.add_argument("--path", dest="path_col", help="path-length column")
    ap.add_argument("--speed", help="speed column")
    ap.add_argument("--tedge", help="edge-time column (-1 = not yet)")
    ap.add_argument("--dt", type=float, help="timestep size, when the file has steps but no time")
    ap.add_argument("--window", type=float, nargs=2, default=WINDOW, metavar=("T0", "T1"))
    ap.add_argument("--init-length", type=float,
                    help="project initiation: length above this (default: --horizon; without either, the "
                         "compute's own initiation time c_ID[8] when the file has it, else length above 0)")
    ap.add_argument("--edge-length", type=float)
    ap.add_argument("--horizon", type=float, help="the horizon [m]: with --side, the paper-definition metrics")
    ap.add_argument("--side", type=float, nargs=2, metavar=("XLO", "XHI"),
                    help="x of the plate's side boundaries (outermost particle columns) [m]")
    ap.add_argument("--seed", type=float, nargs=2, metavar=("SX", "SY"),
                    help="crack seed (default: the tip of the first sample, where the crack is empty)")
    ap.add_argument("--edge-distance", type=float,
                    help="paper edge: tip within this distance of a side (default one horizon; e.g. 1.5 dx)")
    ap.add_argument("--plot", help="write the length/speed plot to this image file")
    ap.add_argument("--json", action="store_true", help="print the metrics as JSON")
    a = ap.parse_args(argv)
    try:
        tips = [a.tip]
        if a.tip is None:
            # no --tip: the file's own crack/tip computes (the Kalthoff-Winkler tips.txt has tipL and
            # tipR: both), else the plain names ('tip', or length/time columns)
            names, _ = read_columns(a.file)
            found = tip_ids(names) if a.columns is None else []
            tips = found if found and "tip" not in found else ["tip"]
        out = {t: _cli_metrics(a, t) for t in tips}
    except (OSError, ValueError) as e:
        print(f"crack_metrics: {e}", file=sys.stderr)
        return 2
    for t, (s, res, paper) in out.items():
        if a.plot:
            plot(s, a.plot if len(out) == 1 else _suffixed(a.plot, t), res)
    if a.json:
        js = {}
        for t, (s, res, paper) in out.items():
            js[t] = dict(res)
            if paper is not None:
                js[t]["paper"] = paper
        print(json.dumps(js[tips[0]] if len(out) == 1 else js))
        return 0
    for t, (s, res, paper) in out.items():
        if len(out) > 1:
            print(f"== compute {t}")
        if paper is None:
            for k, v in res.items():
                print(f"{k} {v}")
            continue
        print(f"{'metric':24s} {'paper definition':>18s} {'project definition':>20s}")
        for k in ("initiation_time", "edge_time", "average_speed", "window_speed", "max_speed_time_window",
                  "max_speed_time", "max_speed", "angle_deg"):
            pk = {"window_speed": "average_speed", "max_speed_time_window": None}.get(k, k)
            pv = paper.get(k)
            jv = res.get(pk) if pk else None
            if k == "average_speed":
                jv = None      # the project has only the window average
            print(f"{k:24s} {_num(pv):>18s} {_num(jv):>20s}")
    return 0


def _suffixed(path, tip):
    import pathlib
    p = pathlib.Path(path)
    return str(p.with_name(f"{p.stem}_{tip}{p.suffix}"))


def _cli_metrics(a, tip):
    """(series, project metrics, paper metrics or None) of compute `tip` for the CLI's options."""
    s = load_series(a.file, columns=a.columns.split(",") if a.columns else None, time=a.time,
                    length=a.length, path_col=a.path_col, speed=a.speed, tedge=a.tedge, dt=a.dt, tip=tip)
    init = a.init_length if a.init_length is not None else (a.horizon or 0.0)
    # beside the paper's definitions the project's are the driver's: the straight 3-D length
    # (a path column is used only when asked for with --path, or without --horizon/--side)
    both = a.horizon is not None or a.side is not None
    path = s.get("path") if (a.path_col or not both) else None
    res = metrics(s["time"], s["length"], s.get("speed"), path, s.get("tedge"),
                  init, a.edge_length, tuple(a.window))
    if a.init_length is None and a.horizon is None and "tinit" in s:
        # no threshold given: the compute's own initiation time (its value 8: length above its
        # horizon), as the driver reports it, not the first sample with any length at all
        hit = np.nonzero(np.asarray(s["tinit"]) >= 0)[0]
        res["initiation_time"] = float(s["tinit"][hit[0]]) if len(hit) else None
    paper = None
    if both:
        if a.horizon is None or a.side is None:
            raise ValueError("the paper-definition metrics need both --horizon and --side")
        if "tx" not in s or "ty" not in s:
            raise ValueError("the paper-definition metrics need the tip x and y columns (c_ID[1], c_ID[2])")
        seed = tuple(a.seed) if a.seed else (float(s["tx"][0]), float(s["ty"][0]))
        paper = paper_metrics(s["time"], s["tx"], s["ty"], seed, a.horizon, tuple(a.side),
                              tuple(a.window), a.edge_distance)
        t_ang = min(res["edge_time"], a.window[1]) if res["edge_time"] is not None else a.window[1]
        res["angle_deg"], res["angle_time"] = crack_angle(s["time"], s["tx"], s["ty"], seed, t_ang)
        res["seed"] = list(seed)
    return s, res, paper


def _num(v):
    return "-" if v is None else f"{v:.6g}"
