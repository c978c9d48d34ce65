"""Error against run time: the Kalthoff-Winkler reference case at several spacings, horizon ratios
or time steps.

Reads the finished reference results of pericrack.cli (one folder per level, as
`run reference --dx DX --np 2 --pair peri/pmb/fast --results FOLDER` leaves them), recomputes the
crack metrics from each result's tip series with the driver's definitions (both: the paper's,
pericrack.analysis.metrics paper_metrics, and the project's, the compute's own values), takes the
finest level as the reference, and writes

  OUT.md    two markdown tables (paper definitions, project definitions; with --fixed-horizon H a
            third: the paper's definitions with the thresholds fixed at H): metrics, error against
            the finest level, paper, wall time, memory; with --agree-with, whether each level
            agrees with that one (initiation and edge within one 4.35 us sample, average speed
            within 5 %) and what the first agreeing level saves in wall time
  OUT.csv   every number of both tables
  OUT.png   each metric's relative error against wall time, one panel per definition (and one
            for the fixed thresholds)
  TIPS/<folder name>_tips.csv   (with --tips TIPS) the tip series behind each row (the deck's
            tips.txt as CSV: time, both computes' 9 values, impactor y, v_y, F_y)

    /usr/bin/python3 -m pericrack study accuracy RESULTS_DIR... [--by dx|dt|m] [--agree-with 0.001] \
        [--tips docs/figures/accuracy/resolution_tips] [--fixed-horizon 3.015e-3] \
        --out docs/figures/accuracy/resolution
"""
import argparse
import json
import pathlib
import shutil

from ..analysis import metrics as crack_metrics, results as kw_results  # (imports no LAMMPS)
from ..cases.kw import SAMPLE_US
from ..output import tables
from ..output.tables import markdown
# (key, label, paper value, kind): kind t = a sample time [us], v = a speed (error also in %), a = other
PAPER_Q = [("pd_initiation_us", "initiation [us]", 30.5, "t"), ("pd_edge_us", "edge [us]", 91.4, "t"),
           ("pd_avg_speed", "avg speed init-edge [m/s]", 1345.0, "v"),
           ("pd_window_speed", "avg speed 52.2-91.4 us [m/s]", 1345.0, "v"),
           ("pd_t_max_speed_window_us", "t of max speed in 52.2-91.4 us [us]", 60.9, "t"),
           ("pd_angle_deg", "angle [deg]", None, "a"),
           ("band_angle_deg", "band angle at 91.35 us [deg]", None, "a"),
           ("impactor_vy_end", "impactor v_y end [m/s]", None, "a")]
PROJECT_Q = [("initiation_us", "initiation [us]", 30.5, "t"), ("edge_us", "edge [us]", 91.4, "t"),
             ("avg_speed", "avg speed 52.2-91.4 us [m/s]", 1345.0, "v"),
             ("t_max_speed_us", "t of max speed [us]", 60.9, "t"), ("max_speed", "max speed [m/s]", None, "v"),
             ("angle_deg", "angle [deg]", None, "a")]
# the paper's definitions with thresholds fixed in millimetres (--fixed-horizon H): initiation
# = in-plane length > H, edge = tip within H of a side, at every level (the paper's own thresholds
# are the level's horizon, so they move with dx)
FIXED_Q = [("fx_initiation_us", "initiation [us]", 30.5, "t"), ("fx_edge_us", "edge [us]", 91.4, "t"),
           ("fx_avg_speed", "avg speed init-edge [m/s]", 1345.0, "v"), ("fx_angle_deg", "angle [deg]", None, "a")]
DEFS = {"paper": (PAPER_Q, ("pd_initiation_us", "pd_edge_us", "pd_avg_speed")),
        "project": (PROJECT_Q, ("initiation_us", "edge_us", "avg_speed")),
        "fixed": (FIXED_Q, ("fx_initiation_us", "fx_edge_us", "fx_avg_speed"))}


def fixed_metrics(result, side, threshold):
    """paper_metrics with the initiation and edge thresholds fixed at `threshold` [m]."""
    s = result["series"]
    _, plate_x = kw_results.plate_geometry(result)
    p = crack_metrics.paper_metrics(s["time"], s[f"{side}_tx"], s[f"{side}_ty"],
                                                     result["seeds"][side], threshold, plate_x)
    us = lambda v: None if v is None else v * 1e6   # noqa: E731
    return {"fx_initiation_us": us(p["initiation_time"]), "fx_edge_us": us(p["edge_time"]),
            "fx_avg_speed": p["average_speed"], "fx_angle_deg": p["angle_deg"]}


def band_angle(folder, result, side="R"):
    """crack_metrics.band_angle of the right crack from the run's damage map at 91.35 us (None
    without one)."""
    f = pathlib.Path(folder) / "reference" / "damage_91.4us.npz"
    if not f.exists():
        return None
    import numpy as np
    z = np.load(f)
    return crack_metrics.band_angle(z["x0"], z["run_damage"], result["seeds"][side],
                                                      1 if side == "R" else -1)[0]


def load(folders, by="dx", fixed=None):
    """One row per folder, sorted so that the finest (reference) level is last."""
    rows = []
    for f in folders:
        r = json.loads((pathlib.Path(f) / "reference" / "result.json").read_text())
        if r.get("status") != "ok":
            raise SystemExit(f"{f}: no finished reference result")
        m = kw_results.case_metrics(r)["R"]       # the left crack is its mirror image
        m.update(fixed_metrics(r, "R", fixed) if fixed else {q: None for q, _, _, _ in FIXED_Q})
        m["band_angle_deg"] = band_angle(f, r)
        horizon, _ = kw_results.plate_geometry(r)
        dx = r["params"]["dx"]
        rows.append(dict(folder=str(f), name=pathlib.Path(f).name, dx=dx, m=horizon / dx, delta=horizon,
                         natoms=r["natoms"], dt=r["dt"], ranks=r["nranks"], wall=r["wall_s"],
                         mem=r["peak_rss_mb_per_rank"], vars=r["params"].get("vars", {}),
                         ties=m.get("pd_t_max_speed_window_ties_us") or [],
                         **{q: m.get(q) for q, _, _, _ in PAPER_Q + PROJECT_Q + FIXED_Q}))
    key = {"dx": lambda r: -r["dx"], "dt": lambda r: -r["dt"], "m": lambda r: r["m"]}[by]
    return sorted(rows, key=key)


def agrees(r, ref, keys):
    """Initiation and edge within one sample of ref's, average speed within 5 % of ref's."""
    (ki, ke, kv) = keys
    tol = SAMPLE_US * (1 + 1e-6)
    for k in (ki, ke):
        if (r[k] is None) != (ref[k] is None):
            return False
        if r[k] is not None and abs(r[k] - ref[k]) > tol:
            return False
    if r[kv] is None or ref[kv] is None:
        return r[kv] is None and ref[kv] is None
    return abs(r[kv] - ref[kv]) <= 0.05 * abs(ref[kv])


def _ref_label(fine, by):
    if by == "dt":
        return f"dt {fine['dt']:.3g} s"
    if by == "m":
        return f"m {fine['m']:.4g}"
    return f"{fine['dx'] * 1e3:g} mm"


def _cell(v, f, kind):
    if v is None:
        return "not reached"
    nd = {"t": ".2f", "v": ".0f", "a": ".2f"}[kind]
    if f is None:
        return f"{v:{nd}}"
    if kind == "v":
        return f"{v:.0f} ({100 * (v - f) / f:+.1f} %)" if f else f"{v:.0f}"
    d = round(v - f, 2) + 0.0          # no "-0.00"
    return f"{v:{nd}} ({d:+.2f})"


def table(rows, defn, by="dx", agree_with=None):
    quants, keys = DEFS[defn]
    fine = rows[-1]
    ref = _ref_label(fine, by)
    agree_ref = None
    if agree_with is not None:
        agree_ref = min(rows, key=lambda r: abs(r["dx"] - agree_with) if by == "dx" else
                        abs(r["dt"] - agree_with) if by == "dt" else abs(r["m"] - agree_with))
    header = ["dx [mm]", "m", "delta [mm]", "points", "dt [s]", "ranks", "wall [s]", "MB/rank"] + [
        f"{label} (err vs {ref})" for _, label, _, _ in quants]
    if agree_ref is not None:
        header.append(f"agrees with {_ref_label(agree_ref, by)} (initiation, edge within one sample; "
                      f"{'avg speed 52.2-91.4 us' if defn == 'project' else 'avg speed init-edge'} within 5 %)")
    cells = []
    for r in rows:
        c = [f"{r['dx'] * 1e3:g}", f"{r['m']:.4g}", f"{r['delta'] * 1e3:.4g}", r["natoms"], f"{r['dt']:.3g}",
             r["ranks"], f"{r['wall']:.1f}", f"{r['mem']:.0f}"] + [_cell(r[q], fine[q], kind) for q, _, _, kind in quants]
        if agree_ref is not None:
            c.append("(itself)" if r is agree_ref else ("yes" if agrees(r, agree_ref, keys) else "no"))
        cells.append(c)
    cells.append(["paper (1 mm)", "3.015", "3.015", "180873", "8.7e-08", "", "", ""]
                 + ["-" if p is None else f"{p:g}" for _, _, p, _ in quants] + ([] if agree_ref is None else [""]))
    lines = markdown(header, cells)
    notes = []
    if defn == "paper":
        for r in rows:
            if len(r["ties"]) > 1:
                notes.append(f"{r['name']}: the largest in-plane tip step in 52.2-91.4 us is at "
                             + ", ".join(f"{t:.2f}" for t in r["ties"]) + " us (a tie; the table gives the first)")
    if agree_ref is not None:
        ok = [r for r in rows if r is not agree_ref and agrees(r, agree_ref, keys)]
        coarse = [r for r in rows if r["dx"] > agree_ref["dx"]] if by == "dx" else []
        first = next((r for r in coarse if agrees(r, agree_ref, keys)), None) if by == "dx" else None
        if by == "dx":
            if first is None:
                notes.append(f"No level coarser than {_ref_label(agree_ref, by)} agrees with it (initiation and "
                             f"edge within one {SAMPLE_US:.2f} us sample, average speed within 5 %).")
            else:
                notes.append(f"Coarsest level that agrees with {_ref_label(agree_ref, by)}: {_ref_label(first, by)}, "
                             f"{first['wall']:.1f} s against {agree_ref['wall']:.1f} s of wall time "
                             f"({100 * (1 - first['wall'] / agree_ref['wall']):.0f} % saved), "
                             f"{first['mem']:.0f} against {agree_ref['mem']:.0f} MB per rank.")
        elif ok:
            notes.append("Agree with " + _ref_label(agree_ref, by) + ": " + ", ".join(_ref_label(r, by) for r in ok))
    return "\n".join(lines + ([""] + notes if notes else []))


def write_csv(rows, path):
    keys = ["name", "dx", "m", "delta", "natoms", "dt", "ranks", "wall", "mem"] + \
        [q for q, _, _, _ in PAPER_Q] + [q for q, _, _, _ in PROJECT_Q + FIXED_Q]
    tables.write_csv(path, keys, rows)


def plot(rows, path, by="dx"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fine = rows[-1]
    defns = ["paper", "project"] + (["fixed"] if any(r["fx_initiation_us"] is not None for r in rows) else [])
    fig, axs = plt.subplots(1, len(defns), figsize=(5.5 * len(defns), 4.2), sharey=True)
    for ax, defn in zip(axs, defns):
        quants, _ = DEFS[defn]
        for q, label, _, _ in quants:
            pts = [(r["wall"], 100 * abs(r[q] - fine[q]) / abs(fine[q]), r) for r in rows[:-1]
                   if r[q] is not None and fine[q] not in (None, 0)]
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=4, label=label)
            for w, e, r in pts:
                tag = {"dx": f"{r['dx'] * 1e3:g}", "dt": f"{r['dt']:.2g}", "m": f"m{r['m']:.4g}"}[by]
                ax.annotate(tag, (w, e), fontsize=6)
        # levels where the finest level's event is reached but this one's is not
        miss = [r for r in rows[:-1] if any(r[q] is None and fine[q] is not None for q, _, _, _ in quants)]
        for r in miss:
            ax.axvline(r["wall"], color="grey", lw=0.6, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_xlabel(f"wall time of the case [s] ({rows[0]['ranks']} ranks)")
        ax.set_title({"paper": "paper definitions", "project": "project definitions",
                      "fixed": "paper definitions, thresholds fixed in mm"}[defn]
                     + " (dotted: an event not reached)", fontsize=9)
        ax.legend(fontsize=6)
    axs[0].set_ylabel(f"|error| vs {_ref_label(fine, by)} [% of its value]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--out", default="accuracy", help="prefix of OUT.md, OUT.csv, OUT.png")
    ap.add_argument("--by", choices=["dx", "dt", "m"], default="dx", help="what the study varies")
    ap.add_argument("--agree-with", type=float,
                    help="the level (dx [m], dt [s] or m) against which agreement is judged")
    ap.add_argument("--tips", help="folder for each level's tips CSV (<folder name>_tips.csv)")
    ap.add_argument("--fixed-horizon", type=float,
                    help="a third table: the paper's definitions with initiation and edge thresholds "
                         "fixed at this length [m] (e.g. 3.015e-3, the 1 mm horizon) at every level")
    a = ap.parse_args(argv)
    rows = load(a.folders, a.by, a.fixed_horizon)
    md = ("Paper definitions (pericrack.analysis.metrics paper_metrics), right crack:\n\n"
          + table(rows, "paper", a.by, a.agree_with)
          + "\n\nProject definitions (the compute's own values), right crack:\n\n"
          + table(rows, "project", a.by, a.agree_with) + "\n")
    if a.fixed_horizon:
        md += (f"\nPaper definitions with the thresholds fixed at {a.fixed_horizon * 1e3:g} mm at every level "
               "(initiation: in-plane length above it; edge: tip within it of a side), right crack:\n\n"
               + table(rows, "fixed", a.by, a.agree_with) + "\n")
    pathlib.Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(a.out + ".md").write_text(md)
    write_csv(rows, a.out + ".csv")
    plot(rows, a.out + ".png", a.by)
    if a.tips:
        d = pathlib.Path(a.tips)
        d.mkdir(parents=True, exist_ok=True)
        for r in rows:
            shutil.copyfile(pathlib.Path(r["folder"]) / "reference" / "tips.csv", d / f"{r['name']}_tips.csv")
    print(md)
