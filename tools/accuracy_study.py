#!/usr/bin/env python3
"""Error against run time: the Kalthoff-Winkler reference case at several spacings.

Reads the finished reference results of tools/pericrack_driver.py (one folder per spacing, as
`run reference --dx DX --np 2 --pair peri/pmb/fast` leaves them), takes the finest spacing as the
reference, and writes a markdown table (metrics, error against the finest, paper, wall time,
memory) and a plot of each metric's error against wall time.

    /usr/bin/python3 tools/accuracy_study.py RESULTS_DIR... [--by dx|dt] --out docs/accuracy  (.md, .png)
"""
import argparse
import json
import pathlib

QUANTITIES = [("initiation_us", "initiation [us]", 30.5), ("edge_us", "edge [us]", 91.4),
              ("avg_speed", "avg speed [m/s]", 1345.0), ("angle_deg", "angle [deg]", None),
              ("impactor_vy_end", "impactor v_y end [m/s]", None)]


def load(folders, by="dx"):
    rows = []
    for f in folders:
        r = json.loads((pathlib.Path(f) / "reference" / "result.json").read_text())
        m = r["metrics"]["R"]
        rows.append(dict(dx=r["params"]["dx"], natoms=r["natoms"], dt=r["dt"], ranks=r["nranks"],
                         wall=r["wall_s"], mem=r["peak_rss_mb_per_rank"], **{q: m.get(q) for q, _, _ in QUANTITIES}))
    return sorted(rows, key=lambda r: -r[by])    # the finest (reference) level last


def table(rows, by="dx"):
    fine = rows[-1]
    ref = f"{fine['dx'] * 1e3:g} mm" if by == "dx" else f"dt {fine['dt']:.3g} s"
    head = "| dx [mm] | points | dt [s] | ranks | wall [s] | MB/rank | " + " | ".join(
        f"{label} (err vs {ref})" for _, label, _ in QUANTITIES) + " |"
    lines = [head, "|" + "---|" * (6 + len(QUANTITIES))]
    for r in rows:
        cells = []
        for q, _, _ in QUANTITIES:
            v, f = r[q], fine[q]
            if v is None:
                cells.append("not reached")
            elif f is None:
                cells.append(f"{v:.4g}")
            else:
                cells.append(f"{v:.4g} ({v - f:+.3g})")
        lines.append(f"| {r['dx'] * 1e3:g} | {r['natoms']} | {r['dt']:.3g} | {r['ranks']} | {r['wall']:.1f} | "
                     f"{r['mem']:.0f} | " + " | ".join(cells) + " |")
    lines.append("| paper (1 mm) | 180873 | 8.7e-08 | | | | " + " | ".join(
        "-" if p is None else f"{p:g}" for _, _, p in QUANTITIES) + " |")
    return "\n".join(lines)


def plot(rows, path, by="dx"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fine = rows[-1]
    fig, ax = plt.subplots(figsize=(6, 4))
    for q, label, _ in QUANTITIES:
        pts = [(r["wall"], abs(r[q] - fine[q]) / abs(fine[q])) for r in rows[:-1]
               if r[q] is not None and fine[q] not in (None, 0)]
        if pts:
            ax.plot(*zip(*pts), "o-", label=label)
            for (w, e), r in zip(pts, [r for r in rows[:-1] if r[q] is not None]):
                ax.annotate(f"{r['dx'] * 1e3:g}" if by == "dx" else f"{r['dt']:.2g}", (w, e), fontsize=6)
    ax.set_xscale("log")
    ax.set_xlabel("wall time of the case [s] (2 ranks)")
    ax.set_ylabel(f"relative error vs dx = {fine['dx'] * 1e3:g} mm" if by == "dx" else
                  f"relative error vs dt = {fine['dt']:.3g} s")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--out", default="accuracy")
    ap.add_argument("--by", choices=["dx", "dt"], default="dx", help="what the study varies")
    a = ap.parse_args()
    rows = load(a.folders, a.by)
    pathlib.Path(a.out + ".md").write_text(table(rows, a.by) + "\n")
    plot(rows, a.out + ".png", a.by)
    print(table(rows, a.by))


if __name__ == "__main__":
    main()
