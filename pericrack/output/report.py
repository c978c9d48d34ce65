"""Tables and figures of Kalthoff-Winkler cases from finished results only (runs nothing): the
paper-definition and project-definition tables with the paper's numbers beside them, the
crack-path table, the paper's figures (pericrack.output.figures), the reference's comparison lines.

  write_tables(label, names, folder, out)   CSV and markdown; returns their paths
  make_figures(label, names, folder, out)   damage maps, speed per series, tips, impactor, layouts
  main_table(names, folder)                 the one table the command line prints"""
import math
import pathlib
import shutil

from . import figures as kw_figures
from ..analysis import speed as crack_speed
from .tables import markdown, write_csv
from ..run.sweep import write_json
from ..cases.kw import (MAP_SAMPLE, RAYLEIGH_STEEL, SAMPLE_US, WINDOW, titled, canonical, case_dir,
                      case_groups, group_of, load_paper, paper_label, series_groups)
from ..analysis.results import METRICS, PAPER_COLS, PD_METRICS, crack_paths, load_results

def path_rows(names, results):
    """Median and quartiles over seeds and both cracks of the path metrics, per group;
    edge times of runs that never reached the edge are censored at the run's end (Kaplan-Meier)."""
    res = load_results(names, results)
    groups = case_groups(names)
    rows = []
    for g, members in groups.items():
        pm = [res[m]["path_metrics"] for m in members if res[m].get("status") == "ok" and res[m].get("path_metrics")]
        per = [p[s] for p in pm for s in "LR"]
        if not per:
            continue
        row = {"case": g, "runs": len(pm), "cracks": len(per),
               "tracked": sum(m.get("tracked", True) for m in per)}
        for k in ("window_speed", "max_speed_window", "max_speed_run", "jump_length", "continuous_length"):
            row[k] = crack_speed.seed_stats([m.get(k) for m in per])
        row["jumps"] = crack_speed.seed_stats([len(m["jumps"]) for m in per])
        row["unc"] = max((m["window_speed_lattice_unc"] or 0.0) for m in per)
        row["edge_km_us"] = crack_speed.km_median([m["edge_us"] if m["edge_us"] is not None else m["t_end_us"]
                                                   for m in per], [m["edge_us"] is None for m in per])
        row["edge_reached"] = sum(m["edge_us"] is not None for m in per)
        row["std_window_speed"] = _stats([m.get("window_speed") for m in per])[1]
        rows.append(row)
    return rows


def _mq(st, scale=1.0, nd=0):
    if not st or st["median"] is None:
        return "-"
    return f"{st['median'] * scale:.{nd}f} [{st['q25'] * scale:.{nd}f}, {st['q75'] * scale:.{nd}f}]"


def _stats(vals):
    v = [x for x in vals if x is not None]
    if not v:
        return None, None, 0
    m = sum(v) / len(v)
    s = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0
    return m, s, len(v)


def table_rows(names, results):
    """One row per (paper case, crack L/R, and both), mean/std over seeds, with the paper's values."""
    paper = load_paper()
    res = load_results(names, results)
    groups = case_groups(names)
    rows = []
    for g, members in groups.items():
        ok = [res[m] for m in members if res[m].get("status") == "ok"]
        failed = [m for m in members if res[m].get("status") == "failed"]
        missing = [m for m in members if res[m].get("status") == "missing"]
        for crack in ("L", "R", "both"):
            sides = "LR" if crack == "both" else crack
            row = {"case": g, "crack": crack, "runs": len(ok), "failed": " ".join(failed),
                   "missing": " ".join(missing)}
            for k in METRICS + PD_METRICS:
                vals = [r["metrics"][s].get(k) for r in ok for s in sides]
                if k == "impactor_vy_end":
                    vals = [r["metrics"]["L"][k] for r in ok]
                m, s, cnt = _stats(vals)
                row[k] = m
                row[k + "_std"] = s
                row[k + "_n"] = cnt
            p = paper.get(g, {})
            for k, pk in PAPER_COLS.items():
                row["paper_" + k] = p.get(pk, "")
            rows.append(row)
    return rows


def _fmt(v, s=None, n=None, nd=1):
    if v is None:
        return "-"
    txt = f"{v:.{nd}f}"
    if s is not None and n and n > 1:
        txt += f" ± {s:.{nd}f}"
    return txt


def write_tables(sweep, names, results, out=None):
    """CSV (every number) and markdown (mean ± std, paper beside) of a sweep; returns their paths."""
    results = pathlib.Path(results)
    out = pathlib.Path(out or results)
    out.mkdir(parents=True, exist_ok=True)
    rows = table_rows(names, results)
    csv_path, md_path = out / f"{sweep}.csv", out / f"{sweep}.md"
    keys = ["case", "crack", "runs", "failed", "missing"]
    for k in METRICS + PD_METRICS:
        keys += [k, k + "_std", k + "_n"]
    keys += ["paper_" + k for k in PAPER_COLS]
    write_csv(csv_path, keys, rows)

    def cell(r, k, nd=1, paper=True):
        txt = _fmt(r[k], r[k + "_std"], r[k + "_n"], nd)
        # an event not reached in every run: the mean is over those that reached it; say how many
        full = r["runs"] * (2 if r["crack"] == "both" else 1)
        if k != "impactor_vy_end" and r[k + "_n"] and r[k + "_n"] < full:
            txt += f" [{r[k + '_n']}/{full}]"
        if paper:
            txt += f" ({r['paper_' + k] or '-'})"
        return txt

    def runs(r):
        return str(r["runs"]) + (f", FAILED: {r['failed']}" if r["failed"] else "") + \
            (f", missing: {r['missing']}" if r["missing"] else "")
    lines = ["Paper definitions (pericrack.analysis.metrics paper_metrics):", ""] + markdown(
        ["case", "crack", "runs", "initiation [us] (paper)", "edge [us] (paper)", "avg speed init-edge [m/s] (paper)",
         "avg speed 52.2-91.4 us [m/s] (paper)", "t of max speed in 52.2-91.4 us [us] (paper)", "t of max speed [us]",
         "angle [deg]", "impactor v_y end [m/s]"],
        [[r["case"], r["crack"], runs(r), cell(r, "pd_initiation_us", 2), cell(r, "pd_edge_us", 2),
          cell(r, "pd_avg_speed", 0), cell(r, "pd_window_speed", 0), cell(r, "pd_t_max_speed_window_us", 2),
          cell(r, "pd_t_max_speed_us", 2, False), cell(r, "pd_angle_deg", 1, False),
          cell(r, "impactor_vy_end", 2, False)] for r in rows])
    lines += ["", "Initiation = first sample with the tip's in-plane distance from the seed above one horizon; "
              "edge = first sample with the tip within one horizon of a side boundary (x); avg speed init-edge = "
              "in-plane length at the edge / (edge - initiation); 52.2-91.4 us = in-plane length difference "
              "between the samples at 52.2 and 91.35 us; max speed = in-plane tip displacement per sample; "
              "angle = seed-to-tip line vs the notch axis at the last sample at or before min(edge, 91.4 us).",
              "", "Project definitions (the compute's own values):", ""]
    lines += markdown(
        ["case", "crack", "runs", "initiation [us] (paper)", "edge [us] (paper)", "avg speed 52.2-91.4 us [m/s] (paper)",
         "t of max speed [us] (paper)", "max 3-D tip speed [m/s] (not a crack speed)", "angle [deg]",
         "impactor v_y end [m/s]"],
        [[r["case"], r["crack"], runs(r), cell(r, "initiation_us", 2), cell(r, "edge_us", 2), cell(r, "avg_speed", 0),
          cell(r, "t_max_speed_us", 2), cell(r, "max_speed", 0, False), cell(r, "angle_deg", 1, False),
          cell(r, "impactor_vy_end", 2, False)] for r in rows])
    prow = path_rows(names, results)
    if prow:
        lines += ["", "Crack path (compute crack/tip values 10-17, pericrack.analysis.speed): continuous "
                  "propagation apart from jumps (arc increments faster than 0.9 c_R = 2558 m/s):", ""]
        lines += markdown(
            ["case", "runs (cracks, tracked)", "continuous speed 52.2-91.4 us [m/s]", "its std [m/s]",
             "max continuous speed in window [m/s]", "max over the run [m/s]", "jumps", "length by jumps [mm]",
             "edge [us] (KM median, reached)"],
            [[r["case"], f"{r['runs']} ({r['cracks']}, {r['tracked']})", f"{_mq(r['window_speed'])} ± {r['unc']:.0f}",
              _fmt(r["std_window_speed"], nd=0), _mq(r["max_speed_window"]), _mq(r["max_speed_run"]), _mq(r["jumps"]),
              _mq(r["jump_length"], 1e3, 1), f"{_fmt(r['edge_km_us'], nd=2)} ({r['edge_reached']}/{r['cracks']})"]
             for r in prow])
        lines += ["", "Median [25 %, 75 %] over seeds and both cracks; ± = the lattice uncertainty of a window "
                  "speed (one spacing over the window); std = sample standard deviation of the window speeds; "
                  "tracked = cracks whose path from the notch tip grew beyond one horizon by 91.4 us (initiated "
                  "at the tip; the others have no window speed and are left out of the speed columns); "
                  "continuous speed = least-squares slope of the continuous length (value 13); max = the "
                  "largest local slope over 5 spacings of advance; edge = Kaplan-Meier median of the paper-definition "
                  "edge time, runs that never reach the edge censored at their end."]
    lines.append("")
    lines.append("Mean ± sample std over seeds (and over both cracks in the 'both' rows); [k/n] = the mean is "
                 "over the k of n cracks that reached the event (the others did not within the run); '-' = not reached "
                 "in the run or not reported; paper values in parentheses. Project: initiation = 3-D seed-to-tip "
                 "length above one horizon; edge = tip within 1.5 dx of the plate's x or y faces; avg speed = "
                 "3-D length interpolated at 52.2 and 91.4 us; max 3-D tip speed = the compute's tip speed (the tip "
                 "jumps between lattice sites: no crack speed); "
                 "angle = seed-to-tip line vs the notch axis at the last sample at or before min(edge, 91.4 us).")
    md_path.write_text("\n".join(lines) + "\n")
    return csv_path, md_path


def publish_tips(label, names, results, out):
    """Copy the tip series behind a table next to it: one case -> OUT/<label>_tips.csv, several
    -> OUT/<label>_tips/<case>_tips.csv (each case's tips.csv, the deck's tips.txt as CSV)."""
    cases = [canonical(n) for n in dict.fromkeys(names)]
    cases = [c for c in dict.fromkeys(cases) if (case_dir(results, c) / "tips.csv").exists()]
    out = pathlib.Path(out)
    paths = []
    for c in cases:
        if len(cases) == 1:
            dst = out / f"{label}_tips.csv"
        else:
            (out / f"{label}_tips").mkdir(parents=True, exist_ok=True)
            dst = out / f"{label}_tips" / f"{c}_tips.csv"
        shutil.copyfile(case_dir(results, c) / "tips.csv", dst)
        paths.append(dst)
    return paths


def make_figures(sweep, names, results, out=None):
    """Damage maps at 91.4 us, speed vs time, tip trajectories, impactor velocity; returns paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    results = pathlib.Path(results)
    out = pathlib.Path(out or results)
    out.mkdir(parents=True, exist_ok=True)
    res = load_results(names, results)
    groups = {}
    for n in dict.fromkeys(names):
        if res[canonical(n)].get("status") == "ok":
            groups.setdefault(group_of(n), []).append(canonical(n))
    paths = []
    if not groups:
        return paths

    def save(fig, what):
        fig.tight_layout()
        p = out / f"{sweep}_{what}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

    # damage maps: first seed of each group, mid-thickness layer, reference positions
    panels = [(f"{titled(paper_label(g), members[0])}, {MAP_SAMPLE * SAMPLE_US:.2f} us",
               case_dir(results, members[0]) / "damage_91.4us.npz")
              for g, members in groups.items() if (case_dir(results, members[0]) / "damage_91.4us.npz").exists()]
    if panels:
        p = out / f"{sweep}_damage_91.4us.png"
        kw_figures.damage_maps(panels, p, time_us=round(MAP_SAMPLE * SAMPLE_US, 2))
        paths.append(p)

    # both cracks' paths of every run, per group (cases with a path.txt only): the speed per
    # series and the path-speed figure below
    runs = {g: [c for m in members for c in crack_paths(case_dir(results, m), res[m]["params"]["dx"])]
            for g, members in groups.items()}
    runs = {g: r for g, r in runs.items() if r}

    # crack speed per series in the paper's window (its Figs. 9 and 12): the continuous path speed
    series = {title: [(paper_label(g, title), runs[g]) for g in gs if g in runs]
              for title, gs in series_groups(list(runs)).items()}
    series = {k: v for k, v in series.items() if v}
    if series:
        p = out / f"{sweep}_speed.png"
        marked = kw_figures.speed_series(series, p, WINDOW, c_r=RAYLEIGH_STEEL)
        paths.append(p)
        # the marked numbers beside the figure: {panel: {case: initial/max (t [s], v [m/s]), cracks}}
        write_json(out / f"{sweep}_speed.json", marked)

    def per_group(key_fn):
        data = {}
        for g, members in groups.items():
            ts, ys = None, []
            for m in members:
                s = res[m]["series"]
                ts = np.array(s["time"]) * 1e6
                ys += key_fn(s)
            data[g] = (ts, np.array(ys))
        return data

    # tip trajectories (reference positions of the tips), every run
    fig, ax = plt.subplots(figsize=(7, 3.8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (g, members) in enumerate(groups.items()):
        for j, m in enumerate(members):
            s = res[m]["series"]
            for side in "LR":
                ax.plot(np.array(s[f"{side}_tx"]) * 1e3, np.array(s[f"{side}_ty"]) * 1e3, ".-", ms=2, lw=0.7,
                        color=colors[i % len(colors)], label=g if (j == 0 and side == "L") else None)
    ax.plot([-100, 100, 100, -100, -100], [0, 0, 100, 100, 0], "k-", lw=0.8)
    for xn in (25, -25):
        ax.plot([xn, xn], [50, 100], "k-", lw=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.legend(fontsize=7)
    save(fig, "tips")

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for g, (t, y) in per_group(lambda s: [s["imp_vy"]]).items():
        ax.plot(t, y.mean(axis=0), label=g)
    ax.set_xlabel("time [us]")
    ax.set_ylabel("impactor v_y [m/s]")
    ax.legend(fontsize=7)
    save(fig, "impactor")

    # continuous crack speed from the crack path: median and quartiles over the runs
    # and both cracks, lattice uncertainty, jumps as markers; cases with a path.txt only
    if runs:
        p = out / f"{sweep}_path_speed.png"
        crack_speed.plot_speeds(runs, p, c_r=RAYLEIGH_STEEL)
        paths.append(p)

    # micro-crack layouts of one seed per case (the paper's Figs. 7 and 10)
    rows = {}
    for title, gs in series_groups(list(groups)).items():
        panels = []
        for g in gs:
            m = next((m for m in groups.get(g, []) if (case_dir(results, m) / "microcracks.txt").exists()), None)
            if m is None:
                continue
            spec = res[m]["params"]
            radius = kw_figures.ZONE_RADIUS.get(spec.get("area")) if spec.get("mc") == "random" else None
            panels.append((titled(paper_label(g, title), m), case_dir(results, m) / "microcracks.txt",
                           {k: tuple(v) for k, v in res[m]["seeds"].items()}, spec["dx"], radius))
        if panels:
            rows[title.split(" (")[0]] = panels
    if rows:
        p = out / f"{sweep}_microcracks.png"
        kw_figures.layouts(rows, p)
        paths.append(p)
    return paths


def main_table(names, results):
    """The one table the command line prints: per case and crack (and both), the paper's
    definitions next to the paper's numbers, and the continuous crack speed; a short legend."""
    rows = table_rows(names, results)
    res = load_results(names, results)
    groups = case_groups(names)
    cont = {}          # (case, crack): the continuous speeds 52.2-91.4 us of the runs' cracks
    for g, members in groups.items():
        pm = [res[m]["path_metrics"] for m in members if res[m].get("status") == "ok" and res[m].get("path_metrics")]
        for crack in ("L", "R", "both"):
            cont[g, crack] = [p[s].get("window_speed") for p in pm for s in ("LR" if crack == "both" else crack)]

    def cell(r, k, nd):
        full = r["runs"] * (2 if r["crack"] == "both" else 1)
        txt = _fmt(r[k], r[k + "_std"], r[k + "_n"], nd)
        if r[k + "_n"] and r[k + "_n"] < full:
            txt += f" [{r[k + '_n']}/{full}]"
        return f"{txt} ({r['paper_' + k] or '-'})"

    def continuous(r):
        m, s, n = _stats(cont.get((r["case"], r["crack"]), []))
        return _fmt(m, s, n, 0)

    def runs(r):
        n = r["runs"]
        txt = f"{n} run{'s' if n != 1 else ''}, {n * (2 if r['crack'] == 'both' else 1)} crack" + \
            ("s" if n * (2 if r["crack"] == "both" else 1) != 1 else "")
        return txt + (f", FAILED: {r['failed']}" if r["failed"] else "") + \
            (f", missing: {r['missing']}" if r["missing"] else "")
    lines = markdown(["case", "crack", "runs", "initiation [us]", "edge [us]", "speed initiation-edge [m/s]",
                      "speed 52.2-91.4 us [m/s]", "continuous speed 52.2-91.4 us [m/s]"],
                     [[r["case"], r["crack"], runs(r), cell(r, "pd_initiation_us", 2), cell(r, "pd_edge_us", 2),
                       cell(r, "pd_avg_speed", 0), cell(r, "pd_window_speed", 0), continuous(r)] for r in rows])
    lines += ["", "Paper's definitions on the tip's in-plane distance from the notch tip: initiation = first sample "
              "beyond one horizon; edge = first sample within one horizon of a side; speed initiation-edge = "
              "length at the edge / (edge - initiation); 52.2-91.4 us = length difference between the samples at "
              "52.2 and 91.35 us / the time between them. Continuous = least-squares slope of the crack path's length without jumps (compute crack/tip value 13) "
              "over 52.2-91.4 us. Mean ± std over runs (and both cracks), [k/n] = k of n cracks reached it, "
              "paper in parentheses."]
    return "\n".join(lines) + "\n"
