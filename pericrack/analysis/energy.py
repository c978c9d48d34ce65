"""The energy budget of fix peri/energy: plot it, run it on the Kalthoff-Winkler plate (the
measurements of docs/energy.md: tests/python/energy_check.py).

  python3 -m pericrack energy plot budget.txt [--out budget.png] [--id en]
      a fix ave/time file with the fix's values (`fix eb all ave/time N 1 N v_t f_en[*] file
      budget.txt`): stacked areas of the stores, the residual as a line; prints the last row
  python3 -m pericrack energy kw [--dx 0.002] [--np 2] [--out DIR]
      the Kalthoff-Winkler deck with `energy yes` (the fix added): budget.txt, budget.png, the
      effective energy release rate of the two cracks against G0
"""
import argparse
import math
import pathlib
import re
import subprocess

import numpy as np

from .. import ROOT
from .files import read_columns
from ..cases.kw import DECK, KWDIR
from ..run.lammps import PLUGIN, child_env, lmp_command

# value index (1-based) -> label, in the order they are stacked
STORES = [(1, "kinetic (body)"), (2, "strain (intact bonds)"), (3, "dissipated (bonds at breaking)"),
          (12, "breaking-step work"), (4, "impactor kinetic"), (5, "penalty contact")]


def budget_columns(names, fid):
    cols = {}
    for k, name in enumerate(names):
        m = re.fullmatch(rf"f_{re.escape(fid)}\[(\d+)\]", name)
        if m:
            cols[int(m.group(1))] = k
    missing = [i for i in (1, 2, 3, 4, 5, 8, 12) if i not in cols]
    if missing:
        raise SystemExit(f"values {missing} of fix {fid} are not in the file (write f_{fid}[*])")
    return cols


def plot(args):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names, data = read_columns(args.file)
    cols = budget_columns(names, args.id)
    if "v_t" in names:
        t, xlabel = data[:, names.index("v_t")] * 1e6, "time [us]"
    else:
        t, xlabel = data[:, 0], "step"
    fig, ax = plt.subplots(figsize=(10, 4.5))
    ax.stackplot(t, *[data[:, cols[i]] for i, _ in STORES], labels=[lab for _, lab in STORES])
    ax.plot(t, data[:, cols[8]], "k--", label="residual E - E0 (kinematic: contact loss)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("energy [J]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_title(pathlib.Path(args.file).name)
    fig.tight_layout()
    out = args.out or str(pathlib.Path(args.file).with_suffix(".png"))
    fig.savefig(out, dpi=120)
    last = data[-1]
    print(f"| {xlabel} | " + " | ".join(lab for _, lab in STORES) + " | residual |")
    print("|---" * (len(STORES) + 2) + "|")
    print(f"| {t[-1]:.4g} | " + " | ".join(f"{last[cols[i]]:.5g}" for i, _ in STORES) +
          f" | {last[cols[8]]:.4g} |")
    print(f"wrote {out}")


def kw_constants(log):
    """{delta, s0, nz, G0} of a Kalthoff-Winkler run from its log's `KW:` line. G0 is the deck's
    (its potential's G0_model); a log of a PMB deck that did not print it gets PMB's
    pi c s0^2 delta^5 / 10 from its micromodulus c."""
    line = re.search(r"^KW: dx .*$", pathlib.Path(log).read_text(), re.M).group(0)
    num = lambda key: (lambda m: m and m.group(1))(re.search(rf" {key} (\S+)", line))   # noqa: E731
    out = {"delta": float(num("delta")), "s0": float(num("s0")), "nz": int(num("nz"))}
    g0 = num("G0")
    out["G0"] = float(g0) if g0 else math.pi * float(num("c")) * out["s0"] ** 2 * out["delta"] ** 5 / 10
    return out


def release_rate(budget, log, dx):
    """The dissipated energy per crack area of a Kalthoff-Winkler run with the deck's `energy yes`
    (budget.txt: v_t f_en[*] c_tipL[13] c_tipR[13] c_tipL[14] c_tipR[14]; log.lammps for its `KW:`
    line): per sample, D / (B L) with D the fix's dissipated energy (value 3), B the plate's
    thickness (nz dx) and L the continuous length of both cracks (compute crack/tip value 13), in
    J/m^2 and in units of the model's G0 (kw_constants; None where L is below two horizons).
    Returns dict(t, D, L, jumps, residual, e0, g, g_over_g0, g0, thickness)."""
    names, data = read_columns(budget)
    col = lambda n: data[:, names.index(n)]   # noqa: E731
    k = kw_constants(log)
    delta, thick, g0 = k["delta"], k["nz"] * dx, k["G0"]
    length = col("c_tipL[13]") + col("c_tipR[13]")
    diss = col("f_en[3]")
    g = [d / (thick * l) if l > 2 * delta else None for d, l in zip(diss, length)]
    return {"t": col("v_t"), "D": diss, "L": length, "jumps": col("c_tipL[14]") + col("c_tipR[14]"),
            "residual": col("f_en[8]"), "e0": float(col("f_en[10]")[-1]), "g": g,
            "g_over_g0": [None if v is None else v / g0 for v in g], "g0": g0, "thickness": thick}


def kw(args):
    """The deck with `energy yes` (its budget.txt), the budget's plot and the release rate."""
    out = pathlib.Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    args_ = ["-in", DECK, "-var", "dx", args.dx, "-var", "out", out, "-var", "energy", "yes", "-var", "kwdir", KWDIR,
             "-var", "plugin", PLUGIN, "-var", "pair", args.pair, "-log", out / "log.lammps", "-nocite"]
    for name, value in args.var or []:
        args_ += ["-var", name, value]
    subprocess.run(lmp_command(args_, args.np), check=True, cwd=ROOT, stdout=subprocess.DEVNULL, env=child_env())
    plot(argparse.Namespace(file=str(out / "budget.txt"), out=None, id="en"))
    r = release_rate(out / "budget.txt", out / "log.lammps", args.dx)
    print(f"dx {args.dx}: thickness {r['thickness']:.4g} m, continuous crack length (both) {r['L'][-1]:.4g} m "
          f"(+ {r['jumps'][-1]:.3g} m by jumps), dissipated {r['D'][-1]:.4g} J")
    if r["L"][-1] > 0:
        g = r["D"][-1] / (r["thickness"] * r["L"][-1])
        print(f"G = D / (B L) = {g:.4g} J/m^2 = {g / r['g0']:.3f} G0 (G0 = {r['g0']:.4g} J/m^2); D includes "
              "the damage under the impactor")
    # the effective energy release rate over time: dissipated energy / (thickness x continuous
    # crack length of both cracks), where the cracks have grown by at least two horizons
    with open(out / "g_t.csv", "w") as fh:
        fh.write("time_us,dissipated_J,length_m,G_over_G0,residual_J,residual_over_E0\n")
        for ti, Li, Di, gi, ri in zip(r["t"], r["L"], r["D"], r["g_over_g0"], r["residual"]):
            fh.write(f"{ti * 1e6:.4f},{Di:.6g},{Li:.6g},{float('nan') if gi is None else gi:.4g},{ri:.6g},"
                     f"{ri / r['e0']:.4g}\n")
    res = r["residual"]
    print(f"residual at the end {res[-1]:.4g} J = {res[-1] / r['e0']:.4%} of the initial energy {r['e0']:.4g} J; "
          f"largest |residual| {np.abs(res).max() / r['e0']:.4%}; G(t) in {out / 'g_t.csv'}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("plot")
    p.add_argument("file")
    p.add_argument("--out")
    p.add_argument("--id", default="en", help="ID of the fix peri/energy (default en)")
    p.set_defaults(func=plot)
    k = sub.add_parser("kw")
    k.add_argument("--dx", type=float, default=0.002)
    k.add_argument("--np", type=int, default=2)
    k.add_argument("--out", default="/tmp/pericrack-kw-energy")
    k.add_argument("--pair", default="peri/pmb/fast")
    k.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="a further deck variable, e.g. --var mc random (repeatable)")
    k.set_defaults(func=kw)
    args = ap.parse_args(argv)
    args.func(args)
