#!/usr/bin/env python3
"""Crack metrics of the paper from a crack-tip time series (compute crack/tip output).

Input: a CSV file with a header line, a LAMMPS `fix ave/time` file (its last '#' line names the
columns), or a `fix print` file (no names: give --columns). Times in seconds (SI), lengths in m.

Metrics (all times in the series' time unit; None when the event is not in the series):
  initiation_time   first time the length exceeds --init-length (default 0: any crack)
  edge_time         first time the edge was reached: the first non-negative value of a 'tedge'
                    column (compute crack/tip c_ID[9], -1 = not yet), else the first time the length
                    reaches --edge-length when given
  average_speed     (L(t1) - L(t0)) / (t1 - t0) over the window [t0, t1] (default 52.2-91.4 us, as in
                    the paper), L linearly interpolated; L is the path length when a 'path' column
                    exists (compute crack/tip c_ID[5]), else the straight length
  mean_speed        mean of the speed samples inside the window (when a speed column exists)
  max_speed, max_speed_time   largest speed sample and the first time it occurs (speed
                    column, else backward differences of L)

Importable: load_series(), metrics(), plot(); CLI: crack_metrics.py FILE [options]."""
import argparse
import json
import math
import sys

import numpy as np

WINDOW = (52.2e-6, 91.4e-6)
ALIASES = {
    "time": ["time", "v_time", "t", "v_t"],
    "length": ["length", "len", "v_length", "v_len", "c_tip[4]"],
    "path": ["path", "v_path", "c_tip[5]"],
    "speed": ["speed", "v_speed", "c_tip[6]"],
    "tedge": ["tedge", "v_tedge", "c_tip[9]"],
    "step": ["step", "timestep"],
}


def _read(path):
    """Column names (or None) and the data rows of a CSV / fix ave/time / fix print file."""
    names, data = None, []
    with open(path) as fh:
        lines = fh.read().splitlines()
    comments = [l for l in lines if l.startswith("#")]
    body = [l for l in lines if l.strip() and not l.startswith("#")]
    if comments and len(comments[-1][1:].split()) > 1:
        names = comments[-1][1:].split()          # fix ave/time: '# TimeStep c_tip[4] ...'
    if body and "," in body[0]:
        rows = [l.split(",") for l in body]
        try:
            [float(v) for v in rows[0]]
        except ValueError:                        # CSV header
            names, rows = [v.strip() for v in rows[0]], rows[1:]
        data = [[float(v) for v in r] for r in rows]
    else:
        data = [[float(v) for v in l.split()] for l in body]
    if not data:
        raise ValueError(f"{path}: no data rows")
    return names, np.array(data, dtype=float)


def _pick(names, want, given):
    """Index of a column: given (name or 1-based number) or by the aliases of `want`."""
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
        if a in low:
            return low.index(a)
    return None


def load_series(path, columns=None, time=None, length=None, path_col=None, speed=None, tedge=None,
                dt=None):
    """Read a series; returns a dict of numpy arrays with keys time, length and, when present,
    path, speed, tedge. columns: names for a file without a header (e.g. fix print output).
    Without a time column, time = step * dt."""
    names, data = _read(path)
    if columns is not None:
        names = list(columns)
    if names is not None and len(names) != data.shape[1]:
        raise ValueError(f"{path}: {data.shape[1]} columns but {len(names)} names")
    out = {}
    for key, given in (("time", time), ("length", length), ("path", path_col), ("speed", speed),
                       ("tedge", tedge), ("step", None)):
        k = _pick(names, key, given)
        if k is not None:
            out[key] = data[:, k]
    if "time" not in out:
        if dt is None or "step" not in out:
            raise ValueError(f"{path}: no time column (name one, or give dt with a step column)")
        out["time"] = out["step"] * dt
    if "length" not in out:
        raise ValueError(f"{path}: no length column")
    return out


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
    ap.add_argument("--time", help="time column (name or 1-based number)")
    ap.add_argument("--length", help="length column")
    ap.add_argument("--path", dest="path_col", help="path-length column")
    ap.add_argument("--speed", help="speed column")
    ap.add_argument("--tedge", help="edge-time column (-1 = not yet)")
    ap.add_argument("--dt", type=float, help="timestep size, when the file has steps but no time")
    ap.add_argument("--window", type=float, nargs=2, default=WINDOW, metavar=("T0", "T1"))
    ap.add_argument("--init-length", type=float, default=0.0)
    ap.add_argument("--edge-length", type=float)
    ap.add_argument("--plot", help="write the length/speed plot to this image file")
    ap.add_argument("--json", action="store_true", help="print the metrics as JSON")
    a = ap.parse_args(argv)
    try:
        s = load_series(a.file, columns=a.columns.split(",") if a.columns else None, time=a.time,
                        length=a.length, path_col=a.path_col, speed=a.speed, tedge=a.tedge, dt=a.dt)
        res = metrics(s["time"], s["length"], s.get("speed"), s.get("path"), s.get("tedge"),
                      a.init_length, a.edge_length, tuple(a.window))
    except (OSError, ValueError) as e:
        print(f"crack_metrics: {e}", file=sys.stderr)
        return 2
    if a.plot:
        plot(s, a.plot, res)
    if a.json:
        print(json.dumps(res))
    else:
        for k, v in res.items():
            print(f"{k} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
