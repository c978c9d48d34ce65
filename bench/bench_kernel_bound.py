#!/usr/bin/env python3
"""What bounds the double lattice-grid kernel: its pass with parts of its work taken out.

The kernel of peri/pmb/fast's double path (src-plugin/fastpair/grid_kernel.cpp) does, per 8
bonds, one square root and two divisions (peri/pmb's arithmetic, which the double path must keep)
and its memory accesses: the positions of both ends, the read-modify-write of the three force
components and of the threshold statistic at both ends. This bench copies the kernel's source to a
scratch folder, builds variants of it with one part of that work removed (the results are then
wrong: they are timings only, never a build of the plugin), links each to bench/bench_grid_kernel.cpp
(the synthetic grid of one rank at 1 mm), and runs them in turn, `--rounds` times, each binary with
`--repeats` interleaved repeats. Printed: the median over the rounds of each binary's median pass
(ms) for the production case (block 4096, one threshold for all sites) and for the same with the
energy and virial sums of a thermo step.

    /usr/bin/python3 bench/bench_kernel_bound.py [--rounds 3] [--repeats 9] [--work /tmp/kernel-bound]

Compiled with the flags the project's build gives the kernel (-O3 -DNDEBUG, no FMA contraction,
-fno-math-errno, -fopenmp-simd); needs a C++17 compiler and a CPU with AVX-512 (F, VL).
"""
import argparse
import pathlib
import re
import shutil
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
KERNEL = ROOT / "src-plugin/fastpair/grid_kernel.cpp"
BENCH = ROOT / "bench/bench_grid_kernel.cpp"
FLAGS = ["-O3", "-DNDEBUG", "-std=gnu++17", "-ffp-contract=off", "-fno-math-errno", "-fopenmp-simd"]
ROWS = {"one threshold": "double, block 4096, one threshold",
        "energy and virial": "double, block 4096, one threshold, energy and virial"}

# each removal: (text of the kernel, what replaces it); the square root gives r = r^2, a division a
# product, and the statistic's two read-modify-writes go
SQRT = ("const __m512d r = _mm512_sqrt_pd(rsq);", "const __m512d r = rsq;")
DIV = [("const __m512d stretch = _mm512_div_pd(dr, r0);", "const __m512d stretch = _mm512_mul_pd(dr, r0);"),
       ("const __m512d q = _mm512_div_pd(rk, _mm512_mask_mov_pd(one, rpos, r));",
        "const __m512d q = _mm512_mul_pd(rk, _mm512_mask_mov_pd(one, rpos, r));")]
STAT = ("""        o = _mm512_loadu_pd(sm + g);
        _mm512_storeu_pd(sm + g, _mm512_mask_max_pd(o, mlo, o, cand));
        o = _mm512_loadu_pd(sm + g + off);
        _mm512_storeu_pd(sm + g + off, _mm512_mask_max_pd(o, mhi, o, cand));
""", "        (void) cand;\n")
VARIANTS = [("as built", []),
            ("no square root", [SQRT]),
            ("no divisions", DIV),
            ("no square root, no divisions", [SQRT] + DIV),
            ("no threshold statistic", [STAT]),
            ("none of the four", [SQRT] + DIV + [STAT])]


def variant_source(text, edits):
    for old, new in edits:
        if text.count(old) != 1:
            sys.exit(f"bench_kernel_bound.py: {KERNEL} no longer has exactly one `{old.strip()}`: "
                     "update this bench's edits to the kernel")
        text = text.replace(old, new)
    return text


def build(work):
    text = KERNEL.read_text()
    binaries = []
    for k, (name, edits) in enumerate(VARIANTS):
        src = work / f"kernel_{k}.cpp"
        src.write_text(variant_source(text, edits))
        exe = work / f"bench_{k}"
        subprocess.run(["c++", *FLAGS, "-I", str(ROOT / "src-plugin"), str(src), str(BENCH), "-o", str(exe)],
                       check=True)
        binaries.append(exe)
    return binaries


def run(exe, repeats):
    # the kernel bench exits 1 when some bond broke (which a variant's wrong arithmetic may do),
    # anything else is a failure
    p = subprocess.run([str(exe), str(repeats)], check=False, capture_output=True, text=True)
    if p.returncode not in (0, 1):
        sys.exit(f"bench_kernel_bound.py: {exe} failed (exit {p.returncode}):\n{p.stdout}{p.stderr}")
    out = p.stdout
    got = {}
    for key, row in ROWS.items():
        m = re.search(rf"^\| {re.escape(row)} \| (\S+) \|", out, re.M)
        if not m:
            sys.exit(f"bench_kernel_bound.py: no row `{row}` in the output of {exe}:\n{out}")
        got[key] = float(m.group(1))
    return got


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--work", default="/tmp/kernel-bound")
    args = ap.parse_args()
    work = pathlib.Path(args.work)
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    binaries = build(work)
    times = [{key: [] for key in ROWS} for _ in VARIANTS]
    for _ in range(args.rounds):
        for k, exe in enumerate(binaries):
            for key, ms in run(exe, args.repeats).items():
                times[k][key].append(ms)
    med = [{key: statistics.median(v) for key, v in t.items()} for t in times]
    print(f"double kernel pass, block 4096, one threshold; median of {args.rounds} rounds of "
          f"{args.repeats} interleaved repeats (ms)")
    print("| kernel | pass | of as built | with energy and virial | of as built |")
    print("|---|---|---|---|---|")
    for (name, _), m in zip(VARIANTS, med):
        print(f"| {name} | {m['one threshold']:.2f} | {m['one threshold'] / med[0]['one threshold']:.2f} | "
              f"{m['energy and virial']:.2f} | {m['energy and virial'] / med[0]['energy and virial']:.2f} |")


if __name__ == "__main__":
    main()
