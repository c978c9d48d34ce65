"""The measurements of docs/energy.md, from the decks and the numpy oracle of test_energy.py
(each also asserted, with a margin, by test_energy.py). A test-side script: it runs the tests'
decks. From the checkout's root, with the env.sh of tools/build.sh sourced:

    PYTHONPATH=. /usr/bin/python3 tests/python/energy_check.py [--np 2] [--work DIR]"""
import argparse
import math
import pathlib
import sys

import numpy as np

import test_energy as te
from conftest import PLUGIN, run_lmp


def check(args):
    """The numbers of docs/energy.md (each also asserted, with a margin, by test_energy.py)."""
    plugin = str(PLUGIN)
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



def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--work", default="/tmp/pericrack-energy-check")
    check(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
