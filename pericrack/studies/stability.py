"""Stability on stiff and extreme cases: the Kalthoff-Winkler deck pushed past the paper.

Runs examples/kalthoff-winkler/kw.in (reference case, no micro-cracks) once per case with one
setting changed -- impact speed, impactor-to-plate mass ratio, horizon ratio m, penalty contact
stiffness relative to the impactor's own limit, time step relative to the Silling-Askari limit --
and records what happened: completed, or stopped with which error; the warnings; whether any
output (log, tips.txt, dumps) holds a non-finite number; the impactor's final velocity, the
crack length at the end and the right crack's initiation and edge times defined the paper's way
(pericrack.analysis.metrics paper_metrics: in-plane distance from the notch tip above one horizon, tip
within one horizon of a side). Writes a markdown table; with --tips DIR each case's tips.txt as
DIR/<case>_tips.csv.

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 -m pericrack study stability [--dx 0.002] [--pair peri/pmb/fast] [--only NAME...] \
        [--keep results/stability] [--tips docs/figures/stability] [--out docs/stability.md]

With --out the table replaces the part of that file between the markers
`<!-- stability-table -->` and `<!-- /stability-table -->`.
"""
import argparse
import math
import pathlib
import re
import shutil
import subprocess
import tempfile
import time

from ..analysis import files, metrics as crack_metrics
from ..analysis.files import tips_csv
from ..cases.kw import DECK
from ..output.tables import markdown, replace_section
from ..run.lammps import PLUGIN, child_env, lmp_command, mpi_prefix

RHO = 8000.0


def penalty_allowed(dt, dx, mass):
    """Largest penalty K that fix peri/impactor accepts at time step dt: its guard asks for
    dt <= 0.5 * 2 / omega with omega^2 = K (1/rho + V/M) (docs/reference/fix_peri_impactor.md)."""
    return 1.0 / (dt * dt * (1.0 / RHO + dx ** 3 / mass))


def cases(plate_mass, dt, dx):
    """(name, what is varied, setting, deck variables)."""
    out = [("reference", "-", "paper: 32 m/s, 1.57 kg, m 3.015, kinematic, 0.467 dt_crit", {})]
    for v in (5, 100, 300):
        out.append((f"v{v}", "impact speed", f"{v} m/s", {"vimp": v}))
    for ratio in (0.01, 0.1, 10, 100):
        out.append((f"mass{ratio:g}", "impactor / plate mass", f"{ratio:g} ({ratio * plate_mass:.3g} kg)",
                    {"mimp": f"{ratio * plate_mass:.6g}"}))
    for m in (2.0, 4.0, 5.0):
        out.append((f"m{m:g}", "horizon ratio m", f"{m:g}", {"horizon_ratio": m}))
    k_ok = penalty_allowed(dt, dx, 1.57)
    for f in (0.01, 0.9, 1.5):
        out.append((f"penalty{f:g}", "penalty K / its limit", f"{f:g} (K = {f * k_ok:.3g} N/m^4)",
                    {"contact": f"penalty {f * k_ok:.6g}"}))
    out.append(("penalty0.9-v300", "penalty and speed", f"0.9 K limit, 300 m/s",
                {"contact": f"penalty {0.9 * k_ok:.6g}", "vimp": 300}))
    out.append(("v300-mass100", "speed and mass", "300 m/s, mass ratio 100",
                {"vimp": 300, "mimp": f"{100 * plate_mass:.6g}"}))
    for frac, lim in ((0.95, 1.0), (1.05, 1.0), (1.05, 2.0), (1.5, 2.0), (2.5, 3.0)):
        name = f"dt{frac:g}" + ("" if lim == 1.0 else f"-limit{lim:g}")
        what = f"{frac:g} dt_crit" + ("" if lim == 1.0 else f" (guard raised to {lim:g})")
        out.append((name, "time step", what, {"dtfrac": frac, "dtlimit": lim}))
    return out


NONFINITE = re.compile(r"(?<![A-Za-z_])[-+]?(nan|inf)(?![A-Za-z_])", re.I)


def nonfinite_files(folder):
    """Names of the output files that hold a non-finite number."""
    bad = []
    for p in sorted(folder.iterdir()):
        if p.is_file() and (p.suffix in (".txt", ".lammpstrj", ".lammps") or p.name.endswith(".lammpstrj.gz")):
            text = files.read_text(p) if p.suffix == ".gz" else p.read_text(errors="replace")
            if p.name == "log.lammps":    # the input echo may spell "inf" in a command
                text = "\n".join(l for l in text.splitlines() if re.match(r"^\s*\d+\s", l))
            if NONFINITE.search(text):
                bad.append(p.name)
    return bad


def parse_output(out, rc):
    """The run's error, warnings, completion, points, time step and stable time step from its
    screen output: the deck's KW line, or, when a time-step guard stopped it at the `timestep`
    command before that line, the guard's own message (the impactor's names the step only)."""
    err = re.search(r"ERROR(?: on proc \d+)?: (.*?)(?: \(\S+:\d+\))?$", out, re.M)
    warns = sorted(set(re.sub(r" \(\S+:\d+\)$", "", w) for w in re.findall(r"^WARNING: (.*)$", out, re.M)))
    res = dict(rc=rc, error=err.group(1) if err else None, warnings=warns,
               completed=rc == 0 and "Total wall time" in out)
    kw = re.search(r"^KW: dx \S+ atoms (\d+) .*? dt (\S+) \((\S+) x stable (\S+)\)", out, re.M)
    guard = re.search(r"timestep (\S+) is \S+ x the stable time step (\S+) ", out)
    contact = re.search(r"timestep (\S+) too large", out)
    if kw:
        res.update(natoms=int(kw.group(1)), dt=float(kw.group(2)), dt_crit=float(kw.group(4)))
    elif guard:
        res.update(dt=float(guard.group(1)), dt_crit=float(guard.group(2)))
    elif contact:
        res["dt"] = float(contact.group(1))
    return res


def run_case(vars_, dx, pair, workdir, nprocs=1, timeout=900):
    workdir.mkdir(parents=True, exist_ok=True)
    v = {"dx": dx, "pair": pair, "out": str(workdir), "kwdir": str(DECK.parent), "plugin": str(PLUGIN), **vars_}
    args = ["-in", DECK, "-log", workdir / "log.lammps", "-nocite"]
    for k, val in v.items():
        args += ["-var", k, val]
    cmd = mpi_prefix(nprocs) + ["stdbuf", "-oL", "-eL"] + lmp_command(args)     # line-buffered: a timeout keeps the output
    t0 = time.time()
    try:
        proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, timeout=timeout,
                              env=child_env())
        out, rc = proc.stdout + proc.stderr, proc.returncode
    except subprocess.TimeoutExpired as e:
        out, rc = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or ""), "timeout"
    wall = time.time() - t0
    res = parse_output(out, rc)
    res.update(wall=wall, nonfinite=nonfinite_files(workdir))
    tips = workdir / "tips.txt"
    try:
        names, rows = files.read_columns(tips)      # kw.in: v_t, c_tipL[1..9], c_tipR[1..9], f_imp[2, 5, 8]
    except (OSError, ValueError):                   # no file, or no sample written
        names, rows = None, []
    if len(rows):
        col = {n: rows[:, k] for k, n in enumerate(names)}
        res.update(t_end=float(col["v_t"][-1]), vy_end=float(col["f_imp[5]"][-1]),
                   crack_mm=1e3 * float(col["c_tipR[4]"][-1]))
        # the right crack the paper's way: seed = the compute's tip before any crack (sample 0)
        t, tx, ty = (list(map(float, col[k])) for k in ("v_t", "c_tipR[1]", "c_tipR[2]"))
        ratio = float(vars_.get("horizon_ratio", 3.015))
        xs = math.floor((0.1 + 0.5 * dx) / dx * (1 + 1e-12)) * dx      # the side columns (kw.in)
        p = crack_metrics.paper_metrics(t, tx, ty, (tx[0], ty[0]), ratio * dx, (-xs, xs))
        res.update(pd_init=p["initiation_time"], pd_edge=p["edge_time"])
    return res


def short(msg, n=150):
    msg = msg.replace("|", "/")
    return msg if len(msg) <= n else msg[:n - 3] + "..."


def table(results):
    header = ["case", "varied", "setting", "dt / dt_crit", "outcome", "warnings", "non-finite in outputs",
              "end time [us]", "impactor v_y end [m/s]", "crack R length [mm]", "R initiation [us]", "R edge [us]",
              "wall [s]"]
    rows = []
    for (name, what, setting, _), r in results:
        outcome = "completed" if r["completed"] else f"stopped: {short(r['error'] or 'rc ' + str(r['rc']))}"
        warns = "; ".join(short(w, 110) for w in r["warnings"]) or "-"
        nf = ", ".join(r["nonfinite"]) or "none"
        fmt = lambda k, f: (f.format(r[k]) if r.get(k) is not None and math.isfinite(r[k]) else "-")   # noqa: E731
        t_end = f"{r['t_end'] * 1e6:.1f}" if r.get("t_end") is not None else "-"
        ratio = f"{r['dt'] / r['dt_crit']:.3f}" if r.get("dt") and r.get("dt_crit") else "-"
        us = lambda k: f"{r[k] * 1e6:.2f}" if r.get(k) is not None else "-"   # noqa: E731
        rows.append([name, what, setting, ratio, outcome, warns, nf, t_end, fmt("vy_end", "{:.2f}"),
                     fmt("crack_mm", "{:.1f}"), us("pd_init"), us("pd_edge"), f"{r['wall']:.0f}"])
    return "\n".join(markdown(header, rows))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, default=0.002)
    ap.add_argument("--pair", default="peri/pmb/fast")
    ap.add_argument("--np", dest="nprocs", type=int, default=1)
    ap.add_argument("--only", nargs="*", help="case names to run")
    ap.add_argument("--keep", help="folder for the runs (default: a temporary one)")
    ap.add_argument("--out", help="markdown file whose stability-table section is replaced")
    ap.add_argument("--tips", help="folder for each case's tips series as <case>_tips.csv")
    a = ap.parse_args(argv)
    if not PLUGIN.exists():
        ap.error(f"{PLUGIN} not built (tools/build.sh)")
    # absolute: each case runs inside its own folder
    base = (pathlib.Path(a.keep) if a.keep else pathlib.Path(tempfile.mkdtemp(prefix="pericrack-stability-"))).resolve()
    # the plate's mass and time step from the reference run
    ref = run_case({}, a.dx, a.pair, base / "reference", a.nprocs)
    if not ref.get("natoms"):
        raise SystemExit(f"reference run failed: {ref}")
    plate_mass = ref["natoms"] * RHO * a.dx ** 3
    results = []
    for c in cases(plate_mass, ref["dt"], a.dx):
        if a.only and c[0] not in a.only and c[0] != "reference":
            continue
        r = ref if c[0] == "reference" else run_case(c[3], a.dx, a.pair, base / c[0], a.nprocs)
        print(f"{c[0]:18s} {'completed' if r['completed'] else 'stopped'}  {r['error'] or ''}  "
              f"non-finite: {r['nonfinite'] or 'none'}  {r['wall']:.0f} s", flush=True)
        results.append((c, r))
        tips = base / c[0] / "tips.txt"
        if a.tips and tips.exists():
            pathlib.Path(a.tips).mkdir(parents=True, exist_ok=True)
            tips_csv(tips, pathlib.Path(a.tips) / f"{c[0]}_tips.csv")
    md = table(results)
    print(md)
    if a.out:
        cmd = "    /usr/bin/python3 -m pericrack study stability " + \
            f"--dx {a.dx:g} --pair {a.pair} --np {a.nprocs}" + (f" --keep {a.keep}" if a.keep else "") + \
            (f" --tips {a.tips}" if a.tips else "") + f" --out {a.out}"
        replace_section(a.out, "<!-- stability-table -->", "<!-- /stability-table -->",
                        f"{cmd}\n\nplate: {ref['natoms']} points at dx = {a.dx * 1e3:g} mm, "
                        f"mass {plate_mass:.3f} kg, Silling-Askari limit {ref['dt_crit']:.4g} s, deck time step "
                        f"{ref['dt']:.4g} s; {a.pair}, {a.nprocs} rank(s)\n\n" + md + "\n")
    if not a.keep:
        shutil.rmtree(base, ignore_errors=True)
