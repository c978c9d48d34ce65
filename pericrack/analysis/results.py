"""The numbers of a finished Kalthoff-Winkler case: both cracks' metrics in the paper's and the
project's definitions (pericrack.analysis.metrics) from its sampled series, and the crack-path
metrics (pericrack.analysis.speed) from its path.txt. Pure Python: imports no LAMMPS.

  case_metrics(result)         {L, R: metrics} of a result (result.json's content)
  load_results(names, folder)  the results of cases, metrics recomputed with these definitions"""
import json
import math
import pathlib

from . import metrics as crack_metrics, speed as crack_speed
from ..cases.kw import WINDOW, canonical, case_dir

METRICS = ["initiation_us", "edge_us", "avg_speed", "t_max_speed_us", "max_speed", "angle_deg",
           "impactor_vy_end"]
# the paper's definitions (pericrack.analysis.metrics paper_metrics): in-plane length beyond one
# horizon, tip within one horizon of a side, length at the edge / (edge - initiation), window
# difference 52.2-91.35 us, time of the maximum in-plane tip speed in the window and over the run
PD_METRICS = ["pd_initiation_us", "pd_edge_us", "pd_avg_speed", "pd_window_speed", "pd_t_max_speed_window_us",
              "pd_t_max_speed_us", "pd_max_speed", "pd_angle_deg"]
PAPER_COLS = {"initiation_us": "initiation_us", "edge_us": "edge_us",
              "avg_speed": "avg_velocity_mps", "t_max_speed_us": "t_max_velocity_us",
              "pd_initiation_us": "initiation_us", "pd_edge_us": "edge_us", "pd_avg_speed": "avg_velocity_mps",
              "pd_window_speed": "avg_velocity_mps", "pd_t_max_speed_window_us": "t_max_velocity_us"}


def crack_metrics_of(series, side, seed_xy, window=WINDOW, horizon=None, plate_x=None):
    """One crack's numbers from the sampled series (SI in, us and m/s out), both definitions
    (pericrack.analysis.metrics): the project's (keys of METRICS: the compute's 3-D initiation and
    edge times, 3-D length window average, compute speed) and, when horizon and plate_x (the x of
    the side columns) are given, the paper's (keys of PD_METRICS: in-plane, one horizon)."""
    import numpy as np
    t = np.array(series["time"])
    L = np.array(series[f"{side}_length"])
    sp = np.array(series[f"{side}_speed"])
    tx, ty = np.array(series[f"{side}_tx"]), np.array(series[f"{side}_ty"])
    m = crack_metrics.metrics(t, L, speed=sp, window=window)
    ti = [v for v in series[f"{side}_tinit"] if v >= 0]
    te = [v for v in series[f"{side}_tedge"] if v >= 0]
    out = {"initiation_us": ti[0] * 1e6 if ti else None, "edge_us": te[0] * 1e6 if te else None,
           "avg_speed": m["average_speed"], "max_speed": m["max_speed"],
           "t_max_speed_us": m["max_speed_time"] * 1e6 if m["max_speed"] > 0 else None}
    # angle of the seed-to-tip line from the notch axis (-y) at the last sample at or before
    # min(edge, 91.4 us)
    t_ang = min(te[0] if te else window[1], window[1])
    out["angle_deg"], _ = crack_metrics.crack_angle(t, tx, ty, seed_xy, t_ang)
    k = crack_metrics.sample_at_or_before(t, t_ang)
    dxp = tx[k] - seed_xy[0] if k is not None else 0.0
    out["outward"] = bool((dxp * (1 if side == "R" else -1)) > 0) if out["angle_deg"] is not None else None
    out["impactor_vy_end"] = series["imp_vy"][-1]
    if horizon is not None and plate_x is not None:
        p = crack_metrics.paper_metrics(t, tx, ty, seed_xy, horizon, plate_x, window)
        us = lambda v: None if v is None else v * 1e6   # noqa: E731
        out.update({"pd_initiation_us": us(p["initiation_time"]), "pd_edge_us": us(p["edge_time"]),
                    "pd_avg_speed": p["average_speed"], "pd_window_speed": p["window_speed"],
                    "pd_t_max_speed_window_us": us(p["max_speed_time_window"]),
                    "pd_t_max_speed_window_ties_us": [t_ * 1e6 for t_ in p["max_speed_times_window"] or []],
                    "pd_max_speed_window": p["max_speed_window"],
                    "pd_t_max_speed_us": us(p["max_speed_time"]), "pd_max_speed": p["max_speed"],
                    "pd_angle_deg": p["angle_deg"], "pd_length_at_edge_mm":
                    None if p["length_at_edge"] is None else p["length_at_edge"] * 1e3})
    return out


def plate_geometry(result):
    """Horizon and x of the side columns of a result: recorded by the worker, or (results of
    older drivers) from the deck's rules: delta = horizon_ratio dx, columns at multiples of dx
    within 100 mm + dx/2."""
    if "horizon" in result and "plate_x" in result:
        return result["horizon"], tuple(result["plate_x"])
    p = result["params"]
    dx = p["dx"]
    ratio = float(p.get("vars", {}).get("horizon_ratio", 3.015))
    xs = math.floor((0.1 + 0.5 * dx) / dx * (1 + 1e-12)) * dx
    return ratio * dx, (-xs, xs)


def case_metrics(result):
    horizon, plate_x = plate_geometry(result)
    return {s: crack_metrics_of(result["series"], s, result["seeds"][s], horizon=horizon, plate_x=plate_x)
            for s in "LR"}


def load_results(names, results):
    """The results of the cases; the metrics of a finished one are recomputed from its series
    with this driver's definitions (a result of an older driver gets the new ones too)."""
    out = {}
    for n in dict.fromkeys(canonical(n) for n in names):
        r = case_dir(results, n) / "result.json"
        out[n] = json.loads(r.read_text()) if r.exists() else {"status": "missing"}
        if out[n].get("status") == "ok":
            out[n]["metrics"] = case_metrics(out[n])
            out[n]["path_metrics"] = path_metrics(case_dir(results, n), out[n])
    return out


def crack_paths(d, dx):
    """[(crack_speed.load_path series, dx)] of the left and the right crack from the case folder's
    path.txt (compute crack/tip's path outputs), or [] when it has none."""
    f = pathlib.Path(d) / "path.txt"
    return [(crack_speed.load_path(f, "tip" + s), dx) for s in "LR"] if f.exists() else []


def path_metrics(d, result):
    """pericrack.analysis.speed's metrics of both cracks from the case's path.txt (compute crack/tip's
    path outputs every `tipevery` steps), or None for results made before it existed."""
    dx = result["params"]["dx"]
    paths = crack_paths(d, dx)
    if not paths:
        return None
    out = {}
    for s, (series, _) in zip("LR", paths):
        m = crack_speed.speed_metrics(series, dx, WINDOW, advance=5 * dx, initiation=result["horizon"])
        m["edge_us"] = result["metrics"][s].get("pd_edge_us")
        m["t_end_us"] = result["series"]["time"][-1] * 1e6
        out[s] = m
    return out
