#!/usr/bin/env python3
"""Kalthoff-Winkler cases of the paper through LAMMPS' Python module (examples/kalthoff-winkler/kw.in).

Commands (see --help of each):
  run CASE...            run the named cases (reference, crescent, density_<m>_s<k>, area_<A>_s<k>)
  sweep NAME             run a sweep: reference | densities | areas | crescent | all, then tabulate
  report NAME|CASE...    tables and figures of a sweep or of named cases from finished results only
  list NAME|CASE...      the cases and their state
  gen-crescent           rewrite examples/kalthoff-winkler/microcracks_crescent.in

Results: ~/pericrack-results/kw-dx<mm>mm[-fast]/<case>/ unless --results ($PERICRACK_RESULTS sets
the root), outside the checkout. Figures (report, run, sweep; tools/kw_figures.py): damage maps at
91.35 us in mm with a colour bar, crack speed per series in the 52.2-91.4 us window (the paper's
Figs. 9 and 12, marked values also in <label>_speed.json), micro-crack layouts (Figs. 7 and 10),
tip paths, impactor velocity, continuous speed per case.

Each case runs in its own process (`mpirun -np N` when N > 1; the worker uses mpi4py), several cases
side by side when the cores allow (--jobs). The runner is tools/sweep.py's (the same for any deck):
a case folder holding a finished result.json is never run again (resume); if its parameters differ
from the requested ones the driver stops, naming what differs, unless --force, which moves the old
folder aside (never deletes it). A result records the build that made it (sha256 of the plugin's
bytes, the host LAMMPS version); one of another build is not reused either: the driver stops,
--force runs it again, --accept-build keeps it as it is. The worker reads the crack tips and the
impactor through the LAMMPS library interface every sample (50 paper steps), not from logs.

A worker dies with its driver (the kernel signals it when the driver dies, even by kill -9), and
holds the lock of its case folder (worker.lock, fcntl.flock) while it runs: a second worker in the
same folder refuses to start, and a driver leaves a locked folder alone. The worker writes only
relative to its folder (its working directory), so a folder renamed under it keeps its writer.

Importable (`from tools import pericrack_driver` with the checkout on sys.path): sweep_cases(),
run_cases(), case_metrics(), write_tables(), make_figures(). Your own deck: tools/sweep.py."""
import argparse
import csv
import functools
import hashlib
import json
import math
import os
import pathlib
import re
import shutil
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
KWDIR = ROOT / "examples" / "kalthoff-winkler"
DECK = KWDIR / "kw.in"
PAPER_CSV = KWDIR / "paper_results.csv"
PLUGIN = pathlib.Path(os.environ.get("PERICRACK_PLUGIN", ROOT / "build" / "pericrackplugin.so"))
sys.path.insert(0, str(ROOT / "tools"))
import crack_metrics  # noqa: E402
import crack_speed  # noqa: E402
import kw_figures  # noqa: E402
import sweep  # noqa: E402  (the runner: resume, one writer per folder, progress; shared with any deck)
from sweep import LOCK, build_difference, lock_folder, lock_holder, _libc_prctl, _set_pdeathsig  # noqa: E402,F401

SAMPLE_US = 50 * 8.7e-8 * 1e6      # the paper's output interval, 4.35 us
MAP_SAMPLE = 21                    # 21 x 4.35 = 91.35 us: the paper's damage-map time
WINDOW = (52.2e-6, 91.4e-6)
# Rayleigh speed of the decks' steel (E 191 GPa, nu 1/4, rho 8000): compute crack/tip's value 18
RAYLEIGH_STEEL = 2842.0
DENSITIES = (0.75, 1.00, 1.25)
AREAS = ("A1", "A0", "A2")
TIP_FIELDS = ["tx", "ty", "tz", "length", "path", "speed", "n", "tinit", "tedge"]
# the paper's definitions (tools/crack_metrics.py paper_metrics): in-plane length beyond one
# horizon, tip within one horizon of a side, length at the edge / (edge - initiation), window
# difference 52.2-91.35 us, time of the maximum in-plane tip speed in the window and over the run
PD_METRICS = ["pd_initiation_us", "pd_edge_us", "pd_avg_speed", "pd_window_speed", "pd_t_max_speed_window_us",
              "pd_t_max_speed_us", "pd_max_speed", "pd_angle_deg"]
METRICS = ["initiation_us", "edge_us", "avg_speed", "t_max_speed_us", "max_speed", "angle_deg",
           "impactor_vy_end"]
PAPER_COLS = {"initiation_us": "initiation_us", "edge_us": "edge_us",
              "avg_speed": "avg_velocity_mps", "t_max_speed_us": "t_max_velocity_us",
              "pd_initiation_us": "initiation_us", "pd_edge_us": "edge_us", "pd_avg_speed": "avg_velocity_mps",
              "pd_window_speed": "avg_velocity_mps", "pd_t_max_speed_window_us": "t_max_velocity_us"}


# ---------------------------------------------------------------------------------------- cases --
def case_spec(name):
    """Deck variables of a case name: reference, crescent, density_<m>_s<k>, area_<A>_s<k>.
    area_A0_s<k> is the same simulation as density_1.00_s<k> (the paper says so too)."""
    if name == "reference":
        return {"mc": "none", "area": "A0", "mult": 1.0, "seed": 1, "paper": "reference"}
    if name == "crescent":
        return {"mc": "crescent", "area": "A0", "mult": 1.0, "seed": 1, "paper": "crescent"}
    parts = name.split("_")
    if len(parts) == 3 and parts[2].startswith("s") and parts[2][1:].isdigit():
        seed = int(parts[2][1:])
        if parts[0] == "density":
            try:
                m = float(parts[1])
            except ValueError:
                m = -1.0
            if not m > 0 or not math.isfinite(m):
                raise ValueError(f"unknown case '{name}': the density multiplier must be a positive number "
                                 f"(the names: {CASE_NAMES})")
            return {"mc": "random", "area": "A0", "mult": m, "seed": seed, "paper": f"density_{m:.2f}"}
        if parts[0] == "area" and parts[1] in AREAS:
            return {"mc": "random", "area": parts[1], "mult": 1.0, "seed": seed, "paper": f"area_{parts[1]}"}
    raise ValueError(f"unknown case '{name}' (the names: {CASE_NAMES})")


def canonical(name):
    """The folder a case runs in: area_A0_s<k> shares density_1.00_s<k>."""
    s = case_spec(name)
    if s["mc"] == "random" and s["area"] == "A0":
        return f"density_{s['mult']:.2f}_s{s['seed']}"
    return name


def group_of(name):
    """Name without the seed: the row of the tables."""
    s = case_spec(name)
    return s["paper"]


SWEEPS = {"reference": "the reference case (no micro-cracks)",
          "crescent": "reference and the crescent benchmark (paper Sec. 3.1)",
          "densities": "reference and density_<m>_s<k>, m = 0.75, 1.00, 1.25 (paper Fig. 9)",
          "areas": "reference and area_<A>_s<k>, A = A1, A0, A2 (paper Fig. 12; area_A0 = density_1.00)",
          "all": "reference, crescent, the densities and the areas (27 cases with 5 seeds)"}
CASE_NAMES = ("reference, crescent, density_<m>_s<k> (micro-crack density m x n0: the paper's 0.75, 1.00, "
              "1.25; seed k), area_<A>_s<k> (zone A1 10 mm, A0 15 mm, A2 20 mm; area_A0_s<k> is "
              "density_1.00_s<k>)")


def sweep_cases(which, seeds=5):
    """Case names of a sweep (SWEEPS), reference first; seeds: a count N (1..N) or a list."""
    ks = sweep.seed_list(seeds)
    dens = [f"density_{m:.2f}_s{k}" for m in DENSITIES for k in ks]
    areas = [f"area_{a}_s{k}" for a in AREAS for k in ks]
    table = {"reference": ["reference"], "crescent": ["reference", "crescent"],
             "densities": ["reference"] + dens, "areas": ["reference"] + areas,
             "all": ["reference", "crescent"] + dens + [c for c in areas if not c.startswith("area_A0")]}
    if which not in table:
        raise ValueError(f"unknown sweep '{which}' (one of: {', '.join(table)})")
    return table[which]


def deck_hash():
    h = hashlib.sha256()
    for p in sorted(KWDIR.glob("*.in")) + [ROOT / "potentials" / "maraging_steel.in"]:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def case_params(name, dx, nsample=27, s0_rule="energy", pair="peri/pmb", deck_vars=None):
    """What a finished result must match to be reused. deck_vars: further deck variables
    (dtfrac, dtlimit, vimp, mimp, contact, horizon_ratio; see kw.in), stored only when given."""
    s = case_spec(canonical(name))
    extra = {"vars": {k: str(v) for k, v in sorted(deck_vars.items())}} if deck_vars else {}
    return {**extra, "case": canonical(name), "dx": float(dx), "nsample": int(nsample), "s0_rule": s0_rule, "pair": pair,
            "mc": s["mc"], "area": s["area"], "mult": s["mult"], "seed": s["seed"], "deck": deck_hash()}


# ------------------------------------------------------------------------------------- build --
def plugin_sha256(path=None):
    """sha256 of the plugin file's bytes (any rebuild with other code changes it); None when
    there is no such file (LAMMPS then reports the failed load)."""
    path = pathlib.Path(path or PLUGIN)
    if not path.is_file():
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def lammps_version():
    """The host LAMMPS' version number (e.g. 20210929), asked in a child process: LAMMPS would
    initialise MPI in the driver itself, whose children then inherit that."""
    code = ("from lammps import lammps\nl = lammps(cmdargs=['-log', 'none', '-screen', 'none', '-nocite'])\n"
            "print(l.version())\nl.close()\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, OMP_NUM_THREADS="1"))
    if out.returncode != 0:
        raise RuntimeError(f"cannot ask the host LAMMPS its version: {out.stderr.strip()[-500:]}")
    return int(out.stdout.split()[-1])


def build_id():
    """What a reused result must have been made with."""
    return {"plugin_sha256": plugin_sha256(), "lammps_version": lammps_version()}


# ---------------------------------------------------------------------------------- crescent --
def crescent_segments(theta_c=-20.0):
    """Tangential 3 mm micro-cracks on three arcs (8, 16, 24 mm) about the right notch tip,
    centred on the expected crack direction theta_c (deg from +x; -20 = 70 deg from the notch axis).
    Returns (x1, y1, x2, y2) offsets from the tip in metres."""
    segs = []
    for radius, offsets in ((0.008, (-30, 0, 30)), (0.016, (-40, -20, 0, 20, 40)),
                            (0.024, (-40, -20, 0, 20, 40))):
        for o in offsets:
            a = math.radians(theta_c + o)
            cx, cy = radius * math.cos(a), radius * math.sin(a)
            tx, ty = -math.sin(a), math.cos(a)          # tangent of the arc
            h = 0.0015
            segs.append((cx - h * tx, cy - h * ty, cx + h * tx, cy + h * ty))
    return segs


def crescent_include():
    lines = ["# Crescent benchmark (paper Sec. 3.1): generated by `tools/pericrack_driver.py gen-crescent`.",
             "# Tangential 3 mm through-thickness micro-cracks on arcs of radius 8, 16, 24 mm about each",
             "# notch tip, spanning +-30/40 deg about the expected crack direction (70 deg from the notch",
             "# axis, outward). Left notch = mirror image. Offsets are from the tip (v_xnotch, v_ytip).",
             "fix             mc all peri/precut units box every ${ne} write ${out}/microcracks.txt &"]
    segs = crescent_segments()
    body = []
    for side in (1, -1):
        for x1, y1, x2, y2 in segs:
            xs = "v_xnotch" if side > 0 else "-v_xnotch"
            body.append(f"                segment $({xs}{side * x1:+.6e}) $(v_ytip{y1:+.6e}) "
                        f"$({xs}{side * x2:+.6e}) $(v_ytip{y2:+.6e}) ${{zlo}} ${{zhi}}")
    lines += [b + " &" for b in body[:-1]] + [body[-1]]
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------ worker --
def _lmp_vars(params, outdir):
    v = {"dx": params["dx"], "mc": params["mc"], "area": params["area"], "mult": params["mult"],
         "seed": params["seed"], "out": str(outdir), "kwdir": str(KWDIR), "norun": 1,
         "nsample": params["nsample"], "plugin": str(PLUGIN), "s0_rule": params["s0_rule"],
         "pair": params.get("pair", "peri/pmb"), **params.get("vars", {})}
    args = []
    for k, val in v.items():
        args += ["-var", k, str(val)]
    return args


def _peak_rss_mb():
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def worker(params, outdir):
    """Run one case in this process (all MPI ranks of COMM_WORLD); rank 0 writes the result.

    Every rank dies with its parent (the driver, or mpirun). Rank 0 holds the folder's lock; all
    files are written relative to the folder, the working directory of every rank."""
    global PLUGIN
    _set_pdeathsig(_libc_prctl(), os.getppid())
    PLUGIN = PLUGIN.resolve()    # before the worker moves into its folder
    import numpy as np
    comm = None
    try:
        from mpi4py import MPI
        comm = MPI.COMM_WORLD if MPI.COMM_WORLD.Get_size() > 1 else None
    except ImportError:
        pass
    rank = comm.Get_rank() if comm else 0
    nranks = comm.Get_size() if comm else 1
    folder = outdir
    os.chdir(folder)
    outdir = pathlib.Path(".")
    lock, refused = None, None
    if rank == 0:
        try:
            lock = lock_folder(outdir)
        except RuntimeError as e:
            refused = f"worker: {folder}: {e}: another worker writes into this folder; not started"
    if comm:
        refused = comm.bcast(refused, root=0)
    if refused:
        if rank == 0:
            print(refused, file=sys.stderr, flush=True)
        return {"status": "refused"}
    from lammps import lammps, LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR
    t0 = time.time()
    build = {"plugin_sha256": plugin_sha256(), "lammps_version": None}    # the bytes it loads
    args = ["-log", "log.lammps", "-screen", "none", "-nocite"] + _lmp_vars(params, outdir)
    lmp = lammps(cmdargs=args, comm=comm) if comm else lammps(cmdargs=args)
    build["lammps_version"] = lmp.version()
    lmp.file(str(DECK))
    ne = int(lmp.extract_variable("ne"))
    natoms = int(lmp.get_natoms())
    dt = float(lmp.extract_variable("dtpd"))
    seeds = {}
    series = {"time": [], "imp_y": [], "imp_vy": [], "imp_fy": [], "contacts": [], "body_py": []}
    for s in "LR":
        for f in TIP_FIELDS:
            series[f"{s}_{f}"] = []
    mc_info = None

    def sample():
        series["time"].append(float(lmp.get_thermo("time")))
        for s in "LR":
            vec = lmp.extract_compute(f"tip{s}", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
            for k, f in enumerate(TIP_FIELDS):
                series[f"{s}_{f}"].append(float(vec[k]))
        imp = [lmp.extract_fix("imp", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k) for k in range(15)]
        series["imp_y"].append(imp[1])
        series["imp_vy"].append(imp[4])
        series["imp_fy"].append(imp[7])
        series["contacts"].append(imp[9])
        # the plate's momentum along y from its particles (mass rho V each), for the momentum
        # balance with the impactor (gather_atoms hands every rank all atoms, ordered by ID)
        vel = np.ctypeslib.as_array(lmp.gather_atoms("v", 1, 3)).reshape(-1, 3)
        series["body_py"].append(float(np.dot(pmass, vel[:, 1])))

    def progress(k):
        if rank == 0:
            tmp = outdir / "progress.json.tmp"
            tmp.write_text(json.dumps({"sample": k, "of": params["nsample"], "time_us": series["time"][-1] * 1e6,
                                       "L_mm": series["L_length"][-1] * 1e3, "R_mm": series["R_length"][-1] * 1e3,
                                       "wall_s": time.time() - t0}))
            os.replace(tmp, outdir / "progress.json")

    lmp.command("run 0 post no")     # set up: bonds, cuts, first sample at t = 0
    pmass = (np.ctypeslib.as_array(lmp.gather_atoms("rmass", 1, 1)) *
             np.ctypeslib.as_array(lmp.gather_atoms("vfrac", 1, 1))).copy()
    for s in "LR":
        vec = lmp.extract_compute(f"tip{s}", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
        seeds[s] = [float(vec[0]), float(vec[1])]
    horizon = float(lmp.extract_variable("delta"))
    plate_x = [float(lmp.extract_variable("xlo_plate")), float(lmp.extract_variable("xhi_plate"))]
    notch = params.get("vars", {}).get("notch", "cut")
    notch_info = {"notch": notch}
    if notch == "cut":
        notch_info["bonds_cut"] = lmp.extract_fix("notch", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0)
    sample()
    if params["mc"] != "none":
        mc_info = {"bonds_cut": lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0),
                   "cracks": lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 1),
                   "cracks_cutting_nothing": lmp.extract_fix("mc", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 2)}
    progress(0)
    damage_map = None
    for k in range(1, params["nsample"] + 1):
        lmp.command(f"run {ne} pre no post no")
        sample()
        progress(k)
        if k == MAP_SAMPLE:
            x0 = lmp.gather_atoms("x0", 1, 3)
            dmg = lmp.gather("c_dmg", 1, 1)
            # run-only damage: precut's per-atom column 2, or damage/atom itself without micro-cracks
            # (gather takes a fix's whole per-atom array: "f_mc[2]" is an unknown fix ID to it and
            # came back as zeros with a warning)
            if params["mc"] == "none":
                run = np.ctypeslib.as_array(lmp.gather("c_dmg", 1, 1)).copy()
            else:
                run = np.ctypeslib.as_array(lmp.gather("f_mc", 1, 2)).reshape(-1, 2)[:, 1].copy()
            if rank == 0:
                damage_map = (np.ctypeslib.as_array(x0).reshape(-1, 3).copy(),
                              np.ctypeslib.as_array(dmg).copy(), run)
    wall = time.time() - t0
    rss = _peak_rss_mb()
    rss_all = comm.allgather(rss) if comm else [rss]
    lmp.close()
    if rank != 0:
        return None
    if damage_map is not None:
        np.savez_compressed(outdir / "damage_91.4us.npz", x0=damage_map[0], damage=damage_map[1],
                            run_damage=damage_map[2], time_us=MAP_SAMPLE * SAMPLE_US)
    result = {"status": "ok", "params": params, "natoms": natoms, "dt": dt, "steps_per_sample": ne,
              "nranks": nranks, "wall_s": wall, "peak_rss_mb_per_rank": max(rss_all),
              "peak_rss_mb_total": sum(rss_all), "seeds": seeds, "horizon": horizon, "plate_x": plate_x,
              "notch": notch_info, "microcracks": mc_info, "build": build, "series": series}
    result["metrics"] = case_metrics(result)
    tips_csv(outdir / "tips.txt", outdir / "tips.csv")
    _write_json(outdir / "result.json", result)
    lock.close()
    return result


def tips_csv(src, dst):
    """The deck's tips.txt (fix ave/time) as CSV with the deck's column names (TimeStep, v_t,
    c_tipL[1..9], c_tipR[1..9], f_imp[2], f_imp[5], f_imp[8]): tools/crack_metrics.py reads it
    with --tip tipL / tipR."""
    lines = pathlib.Path(src).read_text().splitlines()
    names = [l for l in lines if l.startswith("#")][-1][1:].split()
    rows = [l.split() for l in lines if l.strip() and not l.startswith("#")]
    with open(dst, "w") as fh:
        fh.write(",".join(names) + "\n")
        for r in rows:
            fh.write(",".join(r) + "\n")


_write_json = sweep.write_json


# ----------------------------------------------------------------------------------- metrics --
def crack_metrics_of(series, side, seed_xy, window=WINDOW, horizon=None, plate_x=None):
    """One crack's numbers from the sampled series (SI in, us and m/s out), both definitions
    (tools/crack_metrics.py): the project's (keys of METRICS: the compute's 3-D initiation and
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
    # min(edge, 91.4 us) (before issue 12: the first sample at or after, i.e. 95.7 us)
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


# ------------------------------------------------------------------------------------ running --
def case_dir(results, name):
    return pathlib.Path(results) / canonical(name)


def state_of(results, name, params, build=None):
    """'done', 'failed', 'partial', 'new', 'mismatch' (other parameters), 'rebuilt' (another
    build) or 'running' of a case folder (tools/sweep.py state_of)."""
    return sweep.state_of(case_dir(results, name), params, build)


def _worker_cmd(np_, params, outdir):
    # the worker runs in outdir (its working directory); the path is passed for its messages
    return sweep.mpi_prefix(np_) + [sys.executable, str(pathlib.Path(__file__).resolve()), "_worker",
                                    json.dumps(params), str(outdir)]


def _watch(folder):
    """The progress line of a running worker (its progress.json), or None."""
    pj = pathlib.Path(folder) / "progress.json"
    if not pj.exists():
        return None
    pr = json.loads(pj.read_text())
    return (f"{pr['time_us']:6.1f} us ({pr['sample']}/{pr['of']}) L {pr['L_mm']:5.1f} mm R {pr['R_mm']:5.1f} mm  "
            f"{pr['wall_s']:6.0f} s")


def run_cases(names, dx=0.002, results=None, np_=1, jobs=None, nsample=27, s0_rule="energy",
              force=False, echo=print, poll=2.0, pair="peri/pmb", deck_vars=None, accept_build=False):
    """Run the cases not finished yet; returns {canonical name: state} ('done', 'ran', 'failed').
    A finished result with other parameters, or of another build (plugin bytes, host LAMMPS
    version), raises RuntimeError unless force (moved aside and run again); accept_build keeps a
    result of another build as done. A folder whose worker still runs raises RuntimeError.
    The runner is tools/sweep.py's run_cases; each worker takes its folder's lock itself."""
    # absolute: each worker runs inside its case folder
    results = pathlib.Path(results or default_results(dx, pair)).expanduser().resolve()
    results.mkdir(parents=True, exist_ok=True)
    names = list(dict.fromkeys(canonical(n) for n in names))
    env = dict(os.environ, OMP_NUM_THREADS="1", PERICRACK_PLUGIN=str(PLUGIN.resolve()))
    cases = []
    for n in names:
        p = case_params(n, dx, nsample, s0_rule, pair, deck_vars)
        d = case_dir(results, n)
        cases.append(sweep.Case(n, d, p, _worker_cmd(np_, p, d), env=env, out="worker.out", lock=False, watch=_watch))
    jobs = jobs or max(1, (os.cpu_count() or 1) // max(1, np_))
    echo(f"[driver] {len(names)} case(s) in {results}, {np_} rank(s) each")
    return sweep.run_cases(cases, jobs, force, accept_build, build_id, echo, poll, tag="[driver]",
                           rerun_hint="another --results folder")


def default_results(dx, pair="peri/pmb"):
    """~/pericrack-results/kw-dx<mm>mm[-fast] (outside the checkout; $PERICRACK_RESULTS sets the root)."""
    suffix = "" if pair == "peri/pmb" else "-" + pair.split("/")[-1]
    return sweep.DEFAULT_ROOT / f"kw-dx{dx * 1e3:g}mm{suffix}"


# ------------------------------------------------------------------------------------ tables --
def load_paper(path=PAPER_CSV):
    rows = {}
    with open(path) as fh:
        for r in csv.DictReader(l for l in fh if not l.startswith("#")):
            rows[r["case"]] = r
    return rows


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


def path_metrics(d, result):
    """tools/crack_speed.py's metrics of both cracks from the case's path.txt (compute crack/tip's
    path outputs every `tipevery` steps), or None for results made before it existed."""
    f = pathlib.Path(d) / "path.txt"
    if not f.exists():
        return None
    dx = result["params"]["dx"]
    out = {}
    for s in "LR":
        m = crack_speed.speed_metrics(crack_speed.load_path(f, "tip" + s), dx, WINDOW, advance=5 * dx,
                                      initiation=result["horizon"])
        m["edge_us"] = result["metrics"][s].get("pd_edge_us")
        m["t_end_us"] = result["series"]["time"][-1] * 1e6
        out[s] = m
    return out


def case_groups(names):
    """{paper case: [its case names]}, in the order of names."""
    groups = {}
    for n in dict.fromkeys(names):
        groups.setdefault(group_of(n), []).append(canonical(n))
    return groups


def path_rows(names, results):
    """Median and quartiles over seeds and both cracks of the path metrics (issue 13), per group;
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
    with open(csv_path, "w", newline="") as fh:
        w = csv.DictWriter(fh, keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r[k] is None else r[k]) for k in keys})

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
    lines = ["Paper definitions (tools/crack_metrics.py paper_metrics):", "",
             "| case | crack | runs | initiation [us] (paper) | edge [us] (paper) | avg speed init-edge [m/s] (paper) "
             "| avg speed 52.2-91.4 us [m/s] (paper) | t of max speed in 52.2-91.4 us [us] (paper) "
             "| t of max speed [us] | angle [deg] | impactor v_y end [m/s] |",
             "|" + "---|" * 11]
    for r in rows:
        lines.append(f"| {r['case']} | {r['crack']} | {runs(r)} | {cell(r, 'pd_initiation_us', 2)} | "
                     f"{cell(r, 'pd_edge_us', 2)} | {cell(r, 'pd_avg_speed', 0)} | {cell(r, 'pd_window_speed', 0)} | "
                     f"{cell(r, 'pd_t_max_speed_window_us', 2)} | {cell(r, 'pd_t_max_speed_us', 2, False)} | "
                     f"{cell(r, 'pd_angle_deg', 1, False)} | {cell(r, 'impactor_vy_end', 2, False)} |")
    lines += ["", "Initiation = first sample with the tip's in-plane distance from the seed above one horizon; "
              "edge = first sample with the tip within one horizon of a side boundary (x); avg speed init-edge = "
              "in-plane length at the edge / (edge - initiation); 52.2-91.4 us = in-plane length difference "
              "between the samples at 52.2 and 91.35 us; max speed = in-plane tip displacement per sample; "
              "angle = seed-to-tip line vs the notch axis at the last sample at or before min(edge, 91.4 us).",
              "", "Project definitions (the compute's own values):", "",
              "| case | crack | runs | initiation [us] (paper) | edge [us] (paper) | avg speed 52.2-91.4 us [m/s] (paper) "
              "| t of max speed [us] (paper) | max speed [m/s] | angle [deg] | impactor v_y end [m/s] |",
              "|" + "---|" * 10]
    for r in rows:
        lines.append(f"| {r['case']} | {r['crack']} | {runs(r)} | {cell(r, 'initiation_us', 2)} | {cell(r, 'edge_us', 2)} | "
                     f"{cell(r, 'avg_speed', 0)} | {cell(r, 't_max_speed_us', 2)} | {cell(r, 'max_speed', 0, False)} | "
                     f"{cell(r, 'angle_deg', 1, False)} | {cell(r, 'impactor_vy_end', 2, False)} |")
    prow = path_rows(names, results)
    if prow:
        lines += ["", "Crack path (compute crack/tip values 10-17, tools/crack_speed.py; issue 13): continuous "
                  "propagation apart from jumps (arc increments faster than 0.9 c_R = 2558 m/s):", "",
                  "| case | runs (cracks, tracked) | continuous speed 52.2-91.4 us [m/s] | its std [m/s] | max continuous "
                  "speed in window [m/s] | max over the run [m/s] | jumps | length by jumps [mm] | edge [us] "
                  "(KM median, reached) |", "|" + "---|" * 9]
        for r in prow:
            lines.append(f"| {r['case']} | {r['runs']} ({r['cracks']}, {r['tracked']}) | {_mq(r['window_speed'])} ± {r['unc']:.0f} | "
                         f"{_fmt(r['std_window_speed'], nd=0)} | {_mq(r['max_speed_window'])} | "
                         f"{_mq(r['max_speed_run'])} | {_mq(r['jumps'])} | {_mq(r['jump_length'], 1e3, 1)} | "
                         f"{_fmt(r['edge_km_us'], nd=2)} ({r['edge_reached']}/{r['cracks']}) |")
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
                 "3-D length interpolated at 52.2 and 91.4 us; max speed = the compute's 3-D tip speed; "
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


# ----------------------------------------------------------------------------------- figures --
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
    panels = [(f"{_titled(paper_label(g), members[0])}, {MAP_SAMPLE * SAMPLE_US:.2f} us",
               case_dir(results, members[0]) / "damage_91.4us.npz")
              for g, members in groups.items() if (case_dir(results, members[0]) / "damage_91.4us.npz").exists()]
    if panels:
        p = out / f"{sweep}_damage_91.4us.png"
        kw_figures.damage_maps(panels, p, time_us=round(MAP_SAMPLE * SAMPLE_US, 2))
        paths.append(p)

    # crack speed per series in the paper's window (its Figs. 9 and 12): the continuous path speed
    runs = {g: [(crack_speed.load_path(case_dir(results, m) / "path.txt", "tip" + side), res[m]["params"]["dx"])
                for m in members if (case_dir(results, m) / "path.txt").exists() for side in "LR"]
            for g, members in groups.items()}
    runs = {g: r for g, r in runs.items() if r}
    series = {title: [(paper_label(g, title), runs[g]) for g in gs if g in runs]
              for title, gs in series_groups(list(runs)).items()}
    series = {k: v for k, v in series.items() if v}
    if series:
        p = out / f"{sweep}_speed.png"
        marked = kw_figures.speed_series(series, p, WINDOW, c_r=RAYLEIGH_STEEL)
        paths.append(p)
        # the marked numbers beside the figure: {panel: {case: initial/max (t [s], v [m/s]), cracks}}
        _write_json(out / f"{sweep}_speed.json", marked)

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

    # continuous crack speed from the crack path (issue 13): median and quartiles over the runs
    # and both cracks, lattice uncertainty, jumps as markers; cases with a path.txt only
    path_cases = {}
    for g, members in groups.items():
        runs = [(crack_speed.load_path(case_dir(results, m) / "path.txt", "tip" + side), res[m]["params"]["dx"])
                for m in members if (case_dir(results, m) / "path.txt").exists() for side in "LR"]
        if runs:
            path_cases[g] = runs
    if path_cases:
        p = out / f"{sweep}_path_speed.png"
        crack_speed.plot_speeds(path_cases, p, c_r=RAYLEIGH_STEEL)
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
            panels.append((_titled(paper_label(g, title), m), case_dir(results, m) / "microcracks.txt",
                           {k: tuple(v) for k, v in res[m]["seeds"].items()}, spec["dx"], radius))
        if panels:
            rows[title.split(" (")[0]] = panels
    if rows:
        p = out / f"{sweep}_microcracks.png"
        kw_figures.layouts(rows, p)
        paths.append(p)
    return paths


def _titled(label, case):
    return label if label == case else f"{label} ({case})"


def paper_label(group, series=""):
    """The paper's name of a case group: reference, 0.75 n0, n0, 1.25 n0, A1, A0, A2, crescent
    (density_1.00 is A0 in the zone-area series)."""
    if group == "density_1.00" and series.startswith("zone"):
        return "A0"
    return _paper_label(group)


def _paper_label(group):
    """The paper's name of a case group: reference, 0.75 n0, n0, 1.25 n0, A1, A0, A2, crescent."""
    if group.startswith("density_"):
        m = float(group.split("_")[1])
        return "n0" if m == 1.0 else f"{m:g} n0"
    if group.startswith("area_"):
        return group.split("_")[1]
    return group


def series_groups(groups):
    """{panel title: its groups in order} of the groups present: the density series (reference,
    density_*) when a density group is there, the area series (reference, area_A1, A0 =
    density_1.00, area_A2) when area_A1 or area_A2 is, the crescent apart; only reference:
    that alone."""
    dens = sorted((g for g in groups if g.startswith("density_")), key=lambda g: float(g.split("_")[1]))
    area = [g for g in ("area_A1", "area_A0", "area_A2") if g in groups]
    out = {}
    if dens:
        out["density series (paper Fig. 9), zone A0"] = [g for g in ["reference"] + dens if g in groups]
    if any(g in groups for g in ("area_A1", "area_A2")):
        a0 = [] if "area_A0" in area else [g for g in ("density_1.00",) if g in groups]
        order = ["reference"] + [g for g in ("area_A1",) if g in area] + a0 + [g for g in ("area_A0", "area_A2") if g in area]
        out["zone-area series (paper Fig. 12), density n0"] = [g for g in order if g in groups]
    if "crescent" in groups:
        out["crescent (paper Sec. 3.1)"] = [g for g in ("reference", "crescent") if g in groups]
    if not out and "reference" in groups:
        out["reference"] = ["reference"]
    return out


def comparison_row(results, name="reference"):
    """Printable lines per crack: this run next to the paper, the paper's definitions first
    (tools/crack_metrics.py paper_metrics), then the project's (the compute's own values)."""
    rows = [r for r in table_rows([name], results) if r["crack"] != "both"]
    out = [f"{'case':10s} {'crack':5s} {'definition':10s} {'init us':>13s} {'edge us':>13s} {'avg m/s':>12s} "
           f"{'52.2-91.4 m/s':>13s} {'t_vmax us':>13s} {'angle':>6s} {'v_imp end':>9s}   (paper in parentheses)"]
    for r in rows:
        def c(k, nd=1):
            return f"{_fmt(r[k], nd=nd)} ({r['paper_' + k] or '-'})"
        out.append(f"{r['case']:10s} {r['crack']:5s} {'paper':10s} {c('pd_initiation_us', 2):>13s} {c('pd_edge_us', 2):>13s} "
                   f"{c('pd_avg_speed', 0):>12s} {c('pd_window_speed', 0):>13s} {c('pd_t_max_speed_window_us', 2):>13s} "
                   f"{_fmt(r['pd_angle_deg']):>6s} {_fmt(r['impactor_vy_end'], nd=2):>9s}")
        out.append(f"{r['case']:10s} {r['crack']:5s} {'project':10s} {c('initiation_us', 2):>13s} {c('edge_us', 2):>13s} "
                   f"{'-':>12s} {c('avg_speed', 0):>13s} {c('t_max_speed_us', 2):>13s} "
                   f"{_fmt(r['angle_deg']):>6s} {_fmt(r['impactor_vy_end'], nd=2):>9s}")
    res = load_results([name], results).get(canonical(name), {})
    for side in "LR":
        ties = res.get("metrics", {}).get(side, {}).get("pd_t_max_speed_window_ties_us") or []
        if len(ties) > 1:
            out.append(f"{name} {side}: the largest in-plane tip speed in 52.2-91.4 us is reached at "
                       + ", ".join(f"{t_:.2f}" for t_ in ties) + " us (equal steps on the lattice)")
    out.append("paper: in-plane tip distance, initiation > 1 horizon, edge within 1 horizon of a side, avg = length "
               "at edge / (edge - initiation), 52.2-91.4 = sample difference, t_vmax in 52.2-91.4 us; project: "
               "3-D length, edge within 1.5 dx, interpolated window, t_vmax over the run (tools/crack_metrics.py)")
    return "\n".join(out)


# ----------------------------------------------------------------------------------------- CLI --
def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "_worker":
        res = worker(json.loads(argv[1]), argv[2])
        if res is not None and res.get("status") == "refused":
            return 3
        return 0 if res is None or res.get("status") == "ok" else 1
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Results go to ~/pericrack-results/kw-dx<mm>mm[-fast]/ unless --results (outside the checkout; "
               "$PERICRACK_RESULTS sets the root). Each subcommand has its own --help. Your own deck over a grid "
               "of variables and seeds: tools/sweep.py --help. docs/driver.md has worked examples.")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="{run,sweep,report,list,gen-crescent}")
    select = argparse.ArgumentParser(add_help=False)      # which results: every subcommand but gen-crescent
    select.add_argument("--dx", type=float, default=0.002,
                        help="lattice spacing [m] (default 0.002; 0.001 = the paper's 180,873 points)")
    select.add_argument("--results", help="results folder, one sub-folder per case (default "
                                           "~/pericrack-results/kw-dx<mm>mm, -fast appended with --pair "
                                           "peri/pmb/fast; $PERICRACK_RESULTS sets the root)")
    select.add_argument("--seeds", nargs="+", default=["5"], metavar="K",
                        help="seeds of the random cases of a sweep name (a case name carries its own seed, "
                             "e.g. density_1.00_s3): " + sweep.SEEDS_HELP.split(": ", 1)[1] + "; default 5 (seeds 1..5)")
    select.add_argument("--nsample", type=int, default=27,
                        help="4.35 us samples to run (default 27 = 117.45 us, the paper's run)")
    select.add_argument("--s0-rule", default="energy", choices=["energy", "fixed"],
                        help="critical stretch on coarse lattices: energy (default: s0 = 0.01 sqrt(3.015 mm / "
                             "delta), the paper's fracture energy at any dx) or fixed (0.01)")
    select.add_argument("--pair", default="peri/pmb", choices=["peri/pmb", "peri/pmb/fast"],
                        help="pair style (default peri/pmb; peri/pmb/fast: the same physics, faster, see "
                             "docs/performance.md)")
    select.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                        help="a further deck variable, e.g. --var dtfrac 0.25 (time step as a fraction of the "
                             "stable one); see the head of examples/kalthoff-winkler/kw.in; repeatable")
    output = argparse.ArgumentParser(add_help=False)
    output.add_argument("--out", help="folder for tables and figures (default: the results folder); with --out "
                                      "also each case's tips series (<label>_tips.csv, or "
                                      "<label>_tips/<case>_tips.csv for several cases)")
    output.add_argument("--label", help="name stem of the tables and figures (default: the sweep's name, else "
                                        "run-<cases>)")
    running = argparse.ArgumentParser(add_help=False)
    running.add_argument("--np", dest="np_", type=int, default=1, metavar="N", help="MPI ranks per case (default 1)")
    running.add_argument("--jobs", type=int, metavar="N", help="cases side by side (default: cores // np)")
    running.add_argument("--force", action="store_true",
                         help="move aside finished results with other parameters or of another build (kept as "
                              "<case>.old-<time>), and run again")
    running.add_argument("--accept-build", action="store_true",
                         help="reuse finished results of another build (plugin or host LAMMPS) as they are")
    sweeps = "; ".join(f"{k}: {v}" for k, v in SWEEPS.items())
    p = sub.add_parser("run", parents=[select, running, output], help="run the named cases, then tables and figures",
                       description="Run the named cases not finished yet (a finished one with the same parameters "
                                   "and build is reused), then write tables and figures of them.")
    p.add_argument("cases", nargs="+", metavar="CASE", help="case names: " + CASE_NAMES)
    p = sub.add_parser("sweep", parents=[select, running, output], help="run a named sweep, then tables and figures",
                       description="Run the cases of a sweep not finished yet, then write its tables and figures.")
    p.add_argument("sweep", metavar="SWEEP", choices=list(SWEEPS), help="the sweep: " + sweeps)
    p = sub.add_parser("report", parents=[select, output], help="tables and figures from finished results only",
                       description="Tables and the paper's figures (damage maps, speed per series as Figs. 9/12, "
                                   "micro-crack layouts as Figs. 7/10) from the finished cases; runs nothing. "
                                   "Cases not finished are listed as missing.")
    p.add_argument("what", nargs="+", metavar="SWEEP_OR_CASE",
                   help="a sweep (" + ", ".join(SWEEPS) + ") or case names (" + CASE_NAMES + ")")
    p = sub.add_parser("list", parents=[select], help="the cases of a sweep (or named cases) and their state",
                       description="Each case, its folder and its state: new, done, failed, partial, mismatch "
                                   "(other parameters), rebuilt (another build), running.")
    p.add_argument("what", nargs="+", metavar="SWEEP_OR_CASE",
                   help="a sweep (" + ", ".join(SWEEPS) + ") or case names")
    sub.add_parser("gen-crescent", help="rewrite examples/kalthoff-winkler/microcracks_crescent.in",
                   description="Rewrite examples/kalthoff-winkler/microcracks_crescent.in from crescent_segments().")
    a = ap.parse_args(argv)
    if a.cmd == "gen-crescent":
        (KWDIR / "microcracks_crescent.in").write_text(crescent_include())
        return 0
    try:
        if a.dx <= 0 or not math.isfinite(a.dx):
            raise ValueError(f"--dx: a positive spacing in m, not {a.dx}")
        if a.nsample < 1:
            raise ValueError(f"--nsample: at least 1, not {a.nsample}")
        if getattr(a, "np_", 1) < 1 or (getattr(a, "jobs", None) is not None and a.jobs < 1):
            raise ValueError("--np and --jobs: at least 1")
        seeds = sweep.parse_seeds(a.seeds)
        results = pathlib.Path(a.results).expanduser() if a.results else default_results(a.dx, a.pair)
        if a.cmd == "run":
            names = a.cases
        elif a.cmd == "sweep":
            names = sweep_cases(a.sweep, seeds)
        else:
            names = []
            for w in a.what:
                names += sweep_cases(w, seeds) if w in SWEEPS else [w]
        for n in names:
            case_spec(n)
        label = a.sweep if a.cmd == "sweep" else (a.what[0] if a.cmd in ("report", "list") and len(a.what) == 1
                                                  and a.what[0] in SWEEPS else
                                                  "run-" + "-".join(dict.fromkeys(canonical(c) for c in names))[:60])
        if getattr(a, "label", None):
            if not re.fullmatch(r"[A-Za-z0-9._+-]+", a.label):
                raise ValueError(f"--label: letters, digits, '.', '_', '+', '-' only, not {a.label!r}")
            label = a.label
        if a.cmd == "list":
            for n in names:
                print(f"{n:22s} {canonical(n):22s} "
                      f"{state_of(results, n, case_params(n, a.dx, a.nsample, a.s0_rule, a.pair, dict(a.var)), build_id)}")
            return 0
        if a.cmd == "report" and not results.is_dir():
            raise ValueError(f"--results: no results folder {results}")
        states = {}
        if a.cmd in ("run", "sweep"):
            states = run_cases(names, a.dx, results, a.np_, a.jobs, a.nsample, a.s0_rule, a.force,
                               pair=a.pair, deck_vars=dict(a.var), accept_build=a.accept_build)
    except (ValueError, RuntimeError) as e:
        print(f"pericrack_driver: {e}", file=sys.stderr)
        return 2
    csv_p, md_p = write_tables(label, names, results, a.out)
    figs = make_figures(label, names, results, a.out)
    if a.out:
        tips = publish_tips(label, names, results, a.out)
        if tips:
            print(f"[driver] tips series: {len(tips)} file(s) in {tips[0].parent}")
    print(md_p.read_text())
    for g in dict.fromkeys(group_of(n) for n in names):
        if g in ("reference", "crescent"):
            print(comparison_row(results, g))
    print(f"[driver] tables: {csv_p} {md_p}")
    for f in figs:
        print(f"[driver] figure: {f}")
    failed = [n for n, s in states.items() if s == "failed"]
    if failed:
        print(f"[driver] FAILED cases: {' '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
