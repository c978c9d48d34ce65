#!/usr/bin/python3
"""The energy budget of fix peri/energy: plot it, measure it, run it on the Kalthoff-Winkler plate.

  energy_budget.py plot budget.txt [--out budget.png] [--id en]
      a fix ave/time file with the fix's values (`fix eb all ave/time N 1 N v_t f_en[*] file
      budget.txt`): stacked areas of the stores, the residual as a line; prints the last row
  energy_budget.py check [--np 2]
      the measurements of docs/energy.md, from the decks and the numpy oracle of
      tests/python/test_energy.py
  energy_budget.py kw [--dx 0.002] [--np 2] [--out DIR]
      the Kalthoff-Winkler deck with the fix added: budget.txt, budget.png, the effective energy
      release rate of the two cracks against G0
"""
import argparse
import math
import os
import pathlib
import re
import subprocess
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]

# value index (1-based) -> label, in the order they are stacked
STORES = [(1, "kinetic (body)"), (2, "strain (intact bonds)"), (3, "dissipated (bonds at breaking)"),
          (12, "breaking-step work"), (4, "impactor kinetic"), (5, "penalty contact")]


def read_ave_time(path):
    """A fix ave/time file (one row per output): column names from its header and the data."""
    names, rows = None, []
    for line in pathlib.Path(path).read_text().splitlines():
        if line.startswith("#"):
            words = line[1:].split()
            if words and words[0] == "TimeStep":
                names = words
            continue
        if line.strip():
            rows.append([float(v) for v in line.split()])
    if names is None or not rows:
        raise SystemExit(f"{path}: not a fix ave/time file with a header and rows")
    data = np.array(rows)
    if data.shape[1] != len(names):
        raise SystemExit(f"{path}: {data.shape[1]} columns but {len(names)} names in the header")
    return names, data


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
    names, data = read_ave_time(args.file)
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


def check(args):
    """The numbers of docs/energy.md (each also asserted, with a margin, by test_energy.py)."""
    sys.path.insert(0, str(ROOT / "tests" / "python"))
    import test_energy as te
    from conftest import run_lmp
    plugin = str(te_plugin())
    work = pathlib.Path(args.work)
    n = [0]

    def run(script, nprocs=1):
        n[0] += 1
        wd = work / f"run{n[0]}"
        return run_lmp(script, wd, nprocs=nprocs), wd

    print("| measurement | value |\n|---|---|")
    for style in te.STYLES:
        for frac, steps in ((0.5, 400), (0.25, 800)):
            if style != "peri/pmb" and frac != 0.5:
                continue
            _, wd = run(te.standing_wave(plugin, style, frac, steps))
            b = np.loadtxt(wd / "budget.txt")
            first, last = te.snapshots(wd)[0], te.snapshots(wd)[-1]
            i, j, r0 = te.all_bonds(first[:, 1:4])
            e = te.bond_energy(te.stretch(last[:, 1:4], i, j, r0), r0).sum()
            print(f"| elastic wave, {style}, dt = {frac} x stable: max abs(E - E0)/E0 | "
                  f"{np.abs(b[:, 3] - b[0, 3]).max() / b[0, 3]:.3e} |")
            print(f"| elastic wave, {style}, dt = {frac}: strain / numpy bond sum - 1 (last step) | "
                  f"{b[-1, 2] / e - 1:.2e} |")
    for style in te.STYLES:
        log1, wd1 = run(te.split_bar(plugin, style))
        log2, _ = run(te.split_bar(plugin, style), nprocs=args.np)
        r1, r2 = te.thermo_rows(log1), te.thermo_rows(log2)
        diss, count, at_s0 = te.oracle_dissipation(te.snapshots(wd1))
        got = np.array([r["f_en[3]"] for r in r1])
        nb = np.array([r["f_en[9]"] for r in r1])
        d2 = np.array([r["f_en[3]"] for r in r2])
        print(f"| split bar, {style}: dissipated vs oracle, max abs diff / final | "
              f"{np.abs(got - diss).max() / diss[-1]:.2e} (bonds: {int(count[-1])} broken, counts "
              f"{'equal' if (nb == count).all() else 'DIFFER'} at every step) |")
        print(f"| split bar, {style}: {args.np} ranks vs 1, max rel diff of dissipated | "
              f"{np.abs(d2 - got).max() / diss[-1]:.2e} |")
        e0 = r1[0]["f_en[6]"]
        print(f"| split bar, {style}: max abs(residual)/E0; breaking-step work / dissipated | "
              f"{max(abs(r['f_en[8]']) for r in r1) / e0:.2e}; {r1[-1]['f_en[12]'] / r1[-1]['f_en[3]']:.3f} |")
        if style == "peri/pmb":
            area = te.SPLIT_N[1] * te.SPLIT_N[2] * te.DX ** 2
            g0 = math.pi * te.C * te.S0 ** 2 * te.DELTA ** 5 / 10
            g_lat = te.lattice_g0()
            g_run = r1[100]["f_en[3]"] / area
            print(f"| G0 = pi c s0^2 delta^5/10 = 9 K delta s0^2/5 | {g0:.5g} J/m^2 |")
            print(f"| lattice G0 / G0 | {g_lat / g0:.4f} |")
            print(f"| split bar at step 100: D / area / G_lattice; / G0 | {g_run / g_lat:.4f}; "
                  f"{g_run / g0:.4f} (broken {int(count[100])}, one plane {70 * 49}; at s0 they "
                  f"would hold {at_s0[100] / area / g_lat:.4f} G_lattice) |")
    for contact, s0 in (("penalty", 0.003), ("penalty", 1.0), ("kinematic", 1.0)):
        for dt, steps in ((5e-8, 1200), (2.5e-8, 2400)):
            rows = te.thermo_rows(run(te.impact(plugin, contact, s0, dt, steps))[0])
            res = [r["f_en[8]"] / te.IMP_E0 for r in rows]
            worst = max(res, key=abs)
            print(f"| impact, {contact}, s0 {s0}, dt {dt}: residual at the end; worst (of E_imp0) | "
                  f"{res[-1]:.3e}; {worst:.3e} (dissipated {rows[-1]['f_en[3]'] / te.IMP_E0:.4f}, "
                  f"breaking-step {rows[-1]['f_en[12]'] / te.IMP_E0:.2e}) |")


def te_plugin():
    return pathlib.Path(os.environ.get("PERICRACK_PLUGIN", ROOT / "build" / "pericrackplugin.so"))


def kw(args):
    out = pathlib.Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    wrapper = out / "kw-energy.in"
    wrapper.write_text(
        f"include {ROOT / 'examples/kalthoff-winkler/kw.in'}\n"
        "fix en all peri/energy impactor imp\n"
        "fix eb all ave/time ${ne} 1 ${ne} v_t f_en[*] c_tipL[13] c_tipR[13] c_tipL[14] c_tipR[14] "
        f"file {out / 'budget.txt'}\n"
        "thermo_style custom step time f_en[1] f_en[2] f_en[3] f_en[4] f_en[8] c_tipR[4]\n"
        "run ${nsteps}\n")
    cmd = ["lmp", "-in", str(wrapper), "-var", "dx", str(args.dx), "-var", "out", str(out),
           "-var", "norun", "1", "-var", "kwdir", str(ROOT / "examples/kalthoff-winkler"),
           "-var", "plugin", str(te_plugin()), "-var", "pair", args.pair, "-log", str(out / "log.lammps"), "-nocite"]
    for name, value in args.var or []:
        cmd += ["-var", name, value]
    if args.np > 1:
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(args.np)] + cmd
    subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL,
                   env=dict(os.environ, OMP_NUM_THREADS="1"))
    plot(argparse.Namespace(file=str(out / "budget.txt"), out=None, id="en"))
    names, data = read_ave_time(out / "budget.txt")
    line = re.search(r"^KW: dx .*$", (out / "log.lammps").read_text(), re.M).group(0)
    c = float(re.search(r" c (\S+) delta", line).group(1))
    delta = float(re.search(r" delta (\S+) s0", line).group(1))
    s0 = float(re.search(r" s0 (\S+)", line).group(1))
    nz = int(re.search(r" nz (\d+)", line).group(1))
    thick = nz * args.dx
    g0 = math.pi * c * s0 ** 2 * delta ** 5 / 10
    last = data[-1]
    length = last[names.index("c_tipL[13]")] + last[names.index("c_tipR[13]")]
    jumps = last[names.index("c_tipL[14]")] + last[names.index("c_tipR[14]")]
    diss = last[names.index("f_en[3]")]
    print(f"dx {args.dx}: thickness {thick:.4g} m, continuous crack length (both) {length:.4g} m "
          f"(+ {jumps:.3g} m by jumps), dissipated {diss:.4g} J")
    if length > 0:
        g = diss / (thick * length)
        print(f"G = D / (B L) = {g:.4g} J/m^2 = {g / g0:.3f} G0 (G0 = {g0:.4g} J/m^2); D includes "
              "the damage under the impactor")
    # the effective energy release rate over time: dissipated energy / (thickness x continuous
    # crack length of both cracks), where the cracks have grown by at least one horizon
    t = data[:, names.index("v_t")]
    L = data[:, names.index("c_tipL[13]")] + data[:, names.index("c_tipR[13]")]
    D = data[:, names.index("f_en[3]")]
    res = data[:, names.index("f_en[8]")]
    e0 = data[-1, names.index("f_en[10]")]
    with open(out / "g_t.csv", "w") as fh:
        fh.write("time_us,dissipated_J,length_m,G_over_G0,residual_J,residual_over_E0\n")
        for ti, Li, Di, ri in zip(t, L, D, res):
            g = Di / (thick * Li) / g0 if Li > 2 * delta else float("nan")
            fh.write(f"{ti * 1e6:.4f},{Di:.6g},{Li:.6g},{g:.4g},{ri:.6g},{ri / e0:.4g}\n")
    print(f"residual at the end {res[-1]:.4g} J = {res[-1] / e0:.4%} of the initial energy {e0:.4g} J; "
          f"largest |residual| {np.abs(res).max() / e0:.4%}; G(t) in {out / 'g_t.csv'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("plot")
    p.add_argument("file")
    p.add_argument("--out")
    p.add_argument("--id", default="en", help="ID of the fix peri/energy (default en)")
    p.set_defaults(func=plot)
    c = sub.add_parser("check")
    c.add_argument("--np", type=int, default=2)
    c.add_argument("--work", default="/tmp/pericrack-energy-check")
    c.set_defaults(func=check)
    k = sub.add_parser("kw")
    k.add_argument("--dx", type=float, default=0.002)
    k.add_argument("--np", type=int, default=2)
    k.add_argument("--out", default="/tmp/pericrack-kw-energy")
    k.add_argument("--pair", default="peri/pmb/fast")
    k.add_argument("--var", nargs=2, action="append", metavar=("NAME", "VALUE"),
                   help="a further deck variable, e.g. --var mc random (repeatable)")
    k.set_defaults(func=kw)
    args = ap.parse_args()
    args.func(args)


if __name__ == "__main__":
    main()
