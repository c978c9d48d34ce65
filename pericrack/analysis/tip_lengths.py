"""The in-plane crack length of one tip, sample by sample, for several runs side by side: the
distance in the x-y plane from the tip's first reported position (the seed, sample 0) to its
position at each sample (pericrack.analysis.metrics paper_metrics' l_k). Works on unfinished runs
too (a tips.txt the deck writes every sample), so a level that was stopped can still be compared
over the samples it reached.

    /usr/bin/python3 -m pericrack tips LABEL=FILE... [--tip tipR] [--out table.md]

FILE: the deck's tips.txt or the driver's tips.csv. Prints a markdown table (time [us], one
column per run [mm]; '-' past a run's last sample) and the largest difference of each run from
the first one over their common samples.
"""
import argparse
import pathlib

import numpy as np

from . import metrics as crack_metrics


def lengths(path, tip):
    s = crack_metrics.load_series(path, tip=tip)
    x, y = np.asarray(s["tx"]), np.asarray(s["ty"])
    return np.asarray(s["time"]), np.hypot(x - x[0], y - y[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="LABEL=FILE")
    ap.add_argument("--tip", default="tipR")
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    runs = []
    for r in a.runs:
        label, _, path = r.partition("=")
        if not path:
            ap.error(f"'{r}': give LABEL=FILE")
        runs.append((label, *lengths(path, a.tip)))
    n = max(len(t) for _, t, _ in runs)
    t_all = max((t for _, t, _ in runs), key=len)
    lines = ["| t [us] | " + " | ".join(f"{lab} [mm]" for lab, _, _ in runs) + " |",
             "|" + "---|" * (len(runs) + 1)]
    for k in range(n):
        cells = [f"{1e3 * l[k]:.1f}" if k < len(l) else "-" for _, _, l in runs]
        lines.append(f"| {1e6 * t_all[k]:.2f} | " + " | ".join(cells) + " |")
    _, t0, l0 = runs[0]
    notes = []
    for lab, t, l in runs[1:]:
        m = min(len(l0), len(l))
        d = np.abs(l[:m] - l0[:m])
        k = int(np.argmax(d))
        notes.append(f"{lab} vs {runs[0][0]}: largest difference {1e3 * d[k]:.1f} mm at {1e6 * t[k]:.2f} us "
                     f"over the first {m} samples (to {1e6 * t[m - 1]:.2f} us)")
    md = "\n".join(lines) + "\n\n" + "\n".join(notes) + "\n"
    if a.out:
        pathlib.Path(a.out).write_text(md)
    print(md)
