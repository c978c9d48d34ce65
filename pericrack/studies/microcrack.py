"""The micro-crack toughening study: a factorial design over micro-crack length and
zone size, the paper's five configurations in each cell, an orientation contrast, and perturbed
reference runs that measure the model's own run-to-run spread; resumable, with the tables made
from the finished results by one command.

    /usr/bin/python3 -m pericrack study microcrack run    [--results DIR] [--seeds 20] [--dx 0.001] [--np 2]
    /usr/bin/python3 -m pericrack study microcrack report [--results DIR] [--out FOLDER] [--page PAGE]
    (DIR: default studies/microcracks, the study's folder in the repository; see ARCHIVE)
    /usr/bin/python3 -m pericrack study microcrack plan   [--seeds 20]       # what the design still needs
    /usr/bin/python3 -m pericrack study microcrack check-build [--runs R1,R2]  # after a plugin or deck change
    (check-build: archived runs rerun with this plugin; the same results: its sources are
    recorded in builds.json and the study resumes with it; see pericrack.studies.builds)
    --cells L3_R30,L3_R15 (run, report, plan): only these cells, in this order (default: all)

Design (deck variables of examples/kalthoff-winkler/microcracks_random.in):
  cells       micro-crack length L2, L3, L5 (2, 3, 5 mm: about 0.7, 1 and 1.7 horizons at 1 mm)
              x zone R15, R30 (A0's radius 15 or 30 mm, A1 and A2 scaled alike: zscale 1, 2)
  configs     density 0.75, 1.00, 1.25 n0 in A0; A1 and A2 at n0 (the paper's five), per cell
  gap         least distance between two micro-cracks = link + dx = 2.5 dx (compute crack/tip's
              link is 1.5 dx). Measured at 1 mm (pericrack.studies.chains, 2 seeds each): with
              2 mm cracks at 1.25 n0 no cluster of cracked particles holds two micro-cracks; with
              5 mm cracks 3 of 37 clusters do (particles cracked beyond a crack's ends lie up to
              1.55 mm from it), none at a 3.5 mm gap, but 3.5 mm does not fit the densest
              configurations with 5 mm cracks (fix peri/precut places 17-18 of 20 at 1.25 n0),
              3 mm only 0-2 of 5 seeds. So the rule keeps every configuration placeable, and a
              chained pair is a coalescence jump in the compute's outputs, not a speed
  orientation L5 R15 at n0: every crack along (aligned) or across (perpendicular) the reference
              crack path
  reference   `jitter` runs without micro-cracks, the impact speed perturbed by up to +-0.5 %
              (32 (1 + 0.01 (u - 1/2)) m/s, u uniform from a fixed generator): the model's own
              spread. (An impactor offset below one spacing changes nothing at 1 mm: the edges of
              its face lie in the notch slots; docs/microcracks.md)
Measurement: each notch's crack is tracked from a seed at the notch tip (kw.in `tracker tip`);
a crack that does not run so (arrested, jump-joined, no speed) is measured by its run's rerun with
the tracker seeded along the whole notch (`tracker notch`, in DIR/tracker-notch/: it finds the
macro-crack where it started on a flank; measured(), pericrack.studies.tracker). `run` makes
these reruns after every round, before the design decides.
Stopping: the stated design of pericrack.studies.design, a group-sequential test with
O'Brien-Fleming boundaries at 10, 15 and 20 seeds (the ends of the rounds of `round`, default 5):
at a look, a configuration whose window speed (over all cracks, a crack without a speed at 0 m/s)
is resolved against the jittered references or equivalent to them within 25 m/s gets no further
rounds. Every decision uses only finished runs, so a resumed study takes the same ones.
    /usr/bin/python3 -m pericrack study microcrack errors [--trials 2000] [--seed 1] [--page PAGE]
simulates the design's error rates at the study's measured run spreads; `report --page` writes
them too (`--no-errors`: not), with the plan's table.
"""
import argparse
import json
import pathlib

import numpy as np

from . import builds as study_builds, design as study_design, stats as study_stats
from .. import ROOT
from ..analysis.results import crack_paths, load_results
from ..analysis.speed import km_median
from ..cases import kw as kw_cases
from ..output import figures as kw_figures
from ..output.tables import markdown, publish, replace_section
from ..run import worker as kw_worker
from ..run.worker import run_cases

LENGTHS = {"L2": 0.002, "L3": 0.003, "L5": 0.005}
ZONES = {"R15": 1, "R30": 2}
CONFIGS = ["density_0.75", "density_1.00", "density_1.25", "area_A1", "area_A2"]
ORIENTS = ["aligned", "perpendicular"]
# a configuration's zone radius at zscale 1 [m] and density multiplier (microcracks_random.in)
ZONE = {"density_0.75": (0.015, 0.75), "density_1.00": (0.015, 1.0), "density_1.25": (0.015, 1.25),
        "area_A1": (0.010, 1.0), "area_A2": (0.020, 1.0)}
# its number of micro-cracks per tip in units of A0's at n0 (N0): area x density
COUNT = {cfg: (radius / ZONE["density_1.00"][0]) ** 2 * mult for cfg, (radius, mult) in ZONE.items()}
CI_MIN_RUNS = 5        # fewer runs than this: a mean without an interval
JITTER_SEED = 14
# The study's folder in the repository (the default --results): of each run it keeps what the
# report and the resume need, result.json and path.txt, and of seed 1 (reference j1) the damage
# map's mid-thickness layer; the dumps and logs stay on the machine that ran them
# (studies/microcracks/.gitignore). A fresh clone resumes the study and reports it.
ARCHIVE = ROOT / "studies" / "microcracks"
LAYER = "damage_91.4us_layer.npz"
KEPT = ("result.json", "path.txt", LAYER)
# check-build reruns these archived runs (no micro-cracks; the densest and the widest
# configurations, with the most contact and cracking) and compares them byte for byte
CHECK_RUNS = ("reference/j1/reference", "L5_R15/density_1.25_s1", "L3_R30/area_A2_s1")


def gap(dx):
    """Least distance between micro-cracks: the tip compute's link (1.5 dx) plus one spacing."""
    return 2.5 * dx


def cells(dx):
    """[(cell, deck vars, configs)]: the factorial cells, then the orientation contrast."""
    out = []
    for ln, length in LENGTHS.items():
        for zn, zs in ZONES.items():
            out.append((f"{ln}_{zn}", {"mclen": length, "zscale": zs, "mcgap": gap(dx)}, CONFIGS))
    for o in ORIENTS:
        out.append((f"orient_{o}", {"mclen": LENGTHS["L5"], "zscale": 1, "mcgap": gap(dx), "mcorient": o},
                    ["density_1.00"]))
    return out


VIMP = 32.0            # the deck's impact speed [m/s]
JITTER_REL = 0.01      # the perturbed references' impact speeds span VIMP (1 +- JITTER_REL / 2)


def jitters(n):
    """Impact speeds [m/s] of the perturbed reference runs, within +-0.5 % of the deck's."""
    u = np.random.default_rng(JITTER_SEED).random(n)
    return [float(VIMP * (1.0 + JITTER_REL * (v - 0.5))) for v in u]


def case_names(config, seeds):
    return [f"{config}_s{k}" for k in seeds]


def crack_values(results, names):
    """Per crack (both cracks of every finished case): its run ("case"), continuous window speed
    [m/s], time of the largest continuous speed in the window [us] (claim 3), edge time [us] or
    None (never reached), run end [us], paper-definition initiation [us], the longest single
    coalescence jump of its path after the window [mm] (0 without one)."""
    res = load_results(names, results)
    out = []
    for n in dict.fromkeys(kw_cases.canonical(x) for x in names):
        r = res[n]
        if r.get("status") != "ok" or not r.get("path_metrics"):
            continue
        for s in "LR":
            pm, m = r["path_metrics"][s], r["metrics"][s]
            t_max = pm.get("max_speed_window_time") if pm.get("window_speed") is not None else None
            late = [dl for tj, dl in pm.get("jumps", []) if tj > kw_cases.WINDOW[1] + 1e-12]
            out.append({"case": n, "side": s, "window_speed": pm.get("window_speed"),
                        "t_max_us": None if t_max is None else 1e6 * t_max, "edge_us": pm["edge_us"],
                        "t_end_us": pm["t_end_us"], "init_us": m.get("pd_initiation_us"),
                        "late_jump_mm": 1e3 * max(late, default=0.0)})
    return out


def reference_values(results, n_jitter, dx):
    """crack_values of the perturbed references; each its own run (case reference/j<k>)."""
    vals = []
    for k in range(1, n_jitter + 1):
        for v in crack_values(pathlib.Path(results) / "reference" / f"j{k}", ["reference"]):
            vals.append(dict(v, case=f"reference/j{k}"))
    return vals


def reference_anatomy(results, n_jitter=study_design.REF_RUNS, dx=0.001):
    """Per perturbed reference run, its right crack: impact speed [m/s], the coalescence jumps in
    the window [(time us, length mm)], the window speed [m/s] (continuous length, as the study),
    the same least-squares slope of the continuous plus jump length [m/s], and the path's arc
    length at the edge sample 91.35 us [mm]."""
    from ..analysis import speed as crack_speed
    out = []
    for k, v in enumerate(jitters(n_jitter), 1):
        d = pathlib.Path(results) / "reference" / f"j{k}" / "reference"
        if not (d / "result.json").exists():
            continue
        series, _ = crack_paths(d, dx)[1]
        m = crack_speed.speed_metrics(series, dx, kw_cases.WINDOW, advance=5 * dx, initiation=3.015 * dx)
        whole = dict(series, lcont=np.asarray(series["lcont"]) + np.asarray(series["ljump"]))
        mw = crack_speed.speed_metrics(whole, dx, kw_cases.WINDOW, advance=5 * dx, initiation=3.015 * dx)
        w0, w1 = kw_cases.WINDOW
        out.append({"run": f"j{k}", "vimp": v, "window_speed": m["window_speed"], "with_jumps": mw["window_speed"],
                    "jumps": [(1e6 * t, 1e3 * dl) for t, dl in m["jumps"] if w0 - 1e-12 <= t <= w1 + 1e-12],
                    "arc_mm": 1e3 * float(np.interp(91.35e-6, series["t"], series["arc"]))})
    return out


def decided(vals, ref, min_seeds):
    """True when a configuration needs no more seeds under the stated design
    (pericrack.studies.design): at one of its looks it is resolved against the references or
    equivalent to them at the primary margin (or it has all its seeds); never while a crack waits
    for its notch-seeded rerun (measured())."""
    if len({v["case"] for v in vals}) < min_seeds or any(v.get("rerun_missing") for v in vals):
        return False
    return not study_design.evaluate(run_speeds(vals), run_speeds(ref))["pending"]


def select(plan, names):
    """The plan's cells named in names (a comma-separated string or a list), in that order;
    ValueError naming an unknown cell."""
    if not names:
        return plan
    names = names.split(",") if isinstance(names, str) else list(names)
    by = {c[0]: c for c in plan}
    bad = [n for n in names if n not in by]
    if bad:
        raise ValueError(f"unknown cell(s) {', '.join(bad)}; the cells are {', '.join(by)}")
    return [by[n] for n in names]


def simulation(dvars, cfg):
    """What the deck simulates for a cell's configuration: equal keys, equal runs (seed for seed).
    A1 with the zone doubled (20 mm) is A2 at zscale 1 (20 mm), at the same density n0."""
    radius, mult = ZONE[cfg]
    return (round(float(dvars["mclen"]), 9), round(float(dvars["mcgap"]), 9), dvars.get("mcorient", "random"),
            round(radius * float(dvars.get("zscale", 1)), 9), mult)


def owner(cell, cfg, plan, dx):
    """(cell, deck vars, config) that runs this cell's configuration: the first in the full
    design (cells(dx)), then in plan, that simulates the same; so a run is made once and read by
    every cell that holds it."""
    key = simulation(plan_vars(plan, cell), cfg)
    full = cells(dx)
    for c, dvars, configs in full + [x for x in plan if x[0] not in {f[0] for f in full}]:
        for k in configs:
            if simulation(dvars, k) == key:
                return c, dvars, k
    raise ValueError(f"{cell} {cfg}: not in the plan")


def plan_vars(plan, cell):
    return next(dvars for c, dvars, _ in plan if c == cell)


def cell_values(results, cell, cfg, seeds, plan, dx):
    """crack_values of a cell's configuration, seeds 1..seeds, read from its owner's folder (the
    study's runs: each crack tracked from the notch tip)."""
    oc, _, ocfg = owner(cell, cfg, plan, dx)
    return crack_values(pathlib.Path(results) / oc, case_names(ocfg, range(1, seeds + 1)))


def measured_values(results, cell, cfg, seeds, plan, dx, half):
    """The study's measurement of a cell's configuration (measured()), seeds 1..seeds."""
    return measured(results, owner(cell, cfg, plan, dx)[0], cell_values(results, cell, cfg, seeds, plan, dx), half)


def keep_layer(folder):
    """Write LAYER into a finished run's folder from its damage_91.4us.npz (the figures' damage
    maps draw the mid-thickness layer only); nothing when it is there or the map is missing."""
    folder = pathlib.Path(folder)
    full, out = folder / "damage_91.4us.npz", folder / LAYER
    if out.exists() or not full.exists():
        return
    d = np.load(full)
    mid = kw_figures.mid_layer(d["x0"])
    np.savez_compressed(out, **{k: d[k][mid] for k in ("x0", "damage", "run_damage")}, time_us=d["time_us"])


def damage_map(folder):
    """The damage map a figure draws of a run: the full one where the run was made here, else
    the layer the repository keeps; None without either."""
    for f in (pathlib.Path(folder) / "damage_91.4us.npz", pathlib.Path(folder) / LAYER):
        if f.exists():
            return f
    return None


def run(results, seeds=20, dx=0.001, np_=None, jobs=None, n_jitter=study_design.REF_RUNS, rnd=5, min_seeds=10,
        nsample=27, pair="peri/pmb/fast", echo=print, plan=None, accept_build=False, engine=None, extra_vars=None):
    """Run what is not finished; plan: the cells (default cells(dx)); np_, jobs: ranks per run
    and runs side by side (np_ None: kw_worker.layout, per batch); accept_build: keep results of
    another build of the plugin as finished (kw_worker.run_cases); engine: where the runs go
    (pericrack.run.engines; on a dask cluster each round's runs go out together, jobs None: as many
    as its threads); extra_vars: deck variables of every run (references, cells and reruns), e.g.
    another material model."""
    extra = dict(extra_vars or {})
    results = pathlib.Path(results)
    plan = cells(dx) if plan is None else plan
    deck = study_deck(results)
    checks = dict(study_checks(results), accept_build=accept_build, echo=echo, engine=engine)
    rerun_checks = dict(checks, **study_checks(results, reruns=True))
    n, j = kw_worker.layout(n_jitter, np_, jobs, engine)
    refs = [c for k, v in enumerate(jitters(n_jitter), 1) for c in kw_worker.case_list(
        ["reference"], dx, results / "reference" / f"j{k}", n, nsample, pair=pair, deck_vars={"vimp": v, **extra},
        deck=deck, prefix=f"j{k}/")]
    kw_worker.run_case_list(refs, n, j, **checks)
    keep_layer(results / "reference" / "j1" / "reference")
    ref = reference_values(results, n_jitter, dx)
    half = half_speed(ref)

    def rerun(upto):
        """The notch-seeded reruns of the slow cracks of seeds 1..upto (the study's measurement)."""
        runs = slow_runs(results, plan, dx, upto, half)
        n, j = kw_worker.layout(len(runs), np_, jobs, engine)
        reruns = notch_cases(results, runs, dx, n, deck, pair=pair, extra_vars=extra)
        if reruns:
            kw_worker.run_case_list(reruns, n, j, **rerun_checks)
    for start in range(1, seeds + 1, rnd):
        rerun(start - 1)     # before the design decides on the seeds so far
        todo = []
        for cell, _, configs in plan:
            for cfg in configs:
                done = measured_values(results, cell, cfg, start - 1, plan, dx, half)
                if start > 1 and decided(done, ref, min_seeds):
                    continue
                o = owner(cell, cfg, plan, dx)
                if o not in todo:
                    todo.append(o)
        # the round's runs together (one after another here with jobs 1; all at once on a cluster)
        seeds_now = range(start, min(start + rnd, seeds + 1))
        n, j = kw_worker.layout(len(todo) * len(seeds_now), np_, jobs, engine)
        batch = [c for cell, dvars, cfg in todo for c in kw_worker.case_list(
            case_names(cfg, seeds_now), dx, results / cell, n, nsample,
            pair=pair, deck_vars=dict(dvars, **extra), deck=deck, prefix=f"{cell}/")]
        if batch:
            echo(f"[driver] round of seeds {start}-{min(start + rnd - 1, seeds)}: {len(todo)} configuration(s)")
            kw_worker.run_case_list(batch, n, j, **checks)
        for cell, _, cfg in todo:
            keep_layer(results / cell / f"{cfg}_s1")
    rerun(seeds)


def run_deck(params):
    """The current deck hash of an archived run: its case and deck variables (a crescent run's
    pattern is part of it, kw_cases.case_deck), from its recorded parameters."""
    return kw_cases.case_deck(params["case"], params.get("vars"))


def check_build(results, runs=CHECK_RUNS, np_=2, scratch=None, echo=print, infer=()):
    """Rerun archived runs with the current plugin (in scratch, default a new temporary folder)
    and compare each with its archived result.json (study_builds.result_difference) and path.txt.
    Each run's deck is its own: the current deck hash of its case and deck variables (run_deck)
    against the one it recorded (canonical under builds.json), so runs of different decks (a
    crescent pattern's include is part of its deck) are checked together. All the same: the
    current sources, and each distinct current deck hash that differs from its runs' archived
    one, are recorded in the study's builds.json as giving the results of the archive's, so that
    the study resumes with them; returns True. Any difference: nothing recorded, the differences
    echoed; returns False.

    infer: further archived run folders (not rerun) whose deck mapping the check implies: their
    decks differ from the reruns' only in files the reruns do not read (a crescent variant's own
    include, unchanged), so when the reruns show the files in common changed without changing a
    result, each of these runs' current deck is recorded as giving its archived deck's results
    (entry "inferred": the runs it stands for)."""
    import tempfile
    results = pathlib.Path(results)
    same = study_builds.load(results)
    current = kw_worker.build_id()
    src = current.get("plugin_source_sha256")
    if src is None:
        raise RuntimeError(f"{kw_worker.PLUGIN}: no .source sidecar (a copy without it, or an older build): "
                           "its sources are unknown, so no equivalence can be recorded for them")

    def archived_of(names):
        out = {}
        for r in names:
            f = results / r / "result.json"
            if not f.exists():
                raise RuntimeError(f"{f}: no finished run to compare with")
            out[r] = json.loads(f.read_text())
        return out
    archived, inferred = archived_of(runs), archived_of([r for r in infer if r not in runs])
    bases = {study_builds.canonical_sources(res.get("build", {}).get("plugin_source_sha256"), same)
             for res in archived.values()}
    if len(bases) != 1 or None in bases:
        raise RuntimeError(f"the runs {', '.join(runs)} are not of one recorded build ({', '.join(map(str, bases))})")
    base = bases.pop()
    same_decks = study_builds.load_decks(results)
    # {new deck: (archived deck, [runs])} of the runs whose current deck is not their recorded one
    moved, moved_inferred = {}, {}
    for group, into in ((archived, moved), (inferred, moved_inferred)):
        for r, res in group.items():
            old = study_builds.canonical_deck(res["params"]["deck"], same_decks)
            deck = run_deck(res["params"])
            if study_builds.canonical_deck(deck, same_decks) == old:
                continue
            earlier, names = into.setdefault(deck, (old, []))
            if earlier != old:
                raise RuntimeError(f"the deck {deck} stands for two archived decks ({earlier}, {old}): "
                                   f"{', '.join(names)} and {r}")
            names.append(r)
    new_sources = study_builds.canonical_sources(src, same) != base
    if not new_sources and not moved:
        echo(f"[check-build] the plugin's sources {src[:12]} and the decks of the runs {', '.join(runs)} are those "
             "of the archived runs (or recorded as giving their results): nothing to check")
        return True
    scratch = pathlib.Path(scratch or tempfile.mkdtemp(prefix="pericrack-check-build-"))
    diffs = {}
    for r, res in archived.items():
        p = res["params"]
        out = scratch / r.replace("/", "_")
        run_cases([p["case"]], dx=p["dx"], results=out, np_=np_, jobs=1, nsample=p["nsample"], s0_rule=p["s0_rule"],
                  pair=p["pair"], deck_vars=p.get("vars"), echo=echo)
        new = json.loads((out / p["case"] / "result.json").read_text())
        if dict(new.get("params", {}), deck=None) != dict(p, deck=None):
            raise RuntimeError(f"{r}: the rerun's parameters differ from the archived ones: "
                               f"{new.get('params')} against {p}")
        d = study_builds.result_difference(res, dict(new, params=p))     # the parameters checked above
        if (results / r / "path.txt").read_bytes() != (out / p["case"] / "path.txt").read_bytes():
            d.append("path.txt")
        echo(f"[check-build] {r}: " + (f"differs in {', '.join(d)}" if d else "the same"))
        if d:
            diffs[r] = d
    decks = ", ".join(f"{new} (as {old})" for new, (old, _) in moved.items())
    what = " and ".join(w for w, new_ in ((f"the plugin's sources {src[:12]}", new_sources),
                                          (f"the deck {decks}", bool(moved))) if new_)
    if diffs:
        echo(f"[check-build] {what} change results: not recorded; the archived runs are another build or deck "
             f"for them (reruns kept in {scratch})")
        return False
    f = None
    if new_sources:
        f = study_builds.record(results, src, base, list(runs), current.get("lammps_version"))
    for deck, (old, names) in moved.items():
        f = study_builds.record(results, deck, old, names, current.get("lammps_version"), key=study_builds.DECKS)
    implied = {d: v for d, v in moved_inferred.items() if d not in moved} if moved else {}
    for deck, (old, names) in implied.items():
        f = study_builds.record(results, deck, old, list(runs), current.get("lammps_version"),
                                key=study_builds.DECKS, inferred=names)
    echo(f"[check-build] {what} give the results of the archived runs ({base[:12]}) on {len(runs)} runs: "
         f"recorded in {f}" + (f"; inferred from them, {len(implied)} more decks "
                               f"({sum(len(n) for _, n in implied.values())} archived runs)" if implied else ""))
    return True


def _ci(vals, key, nd=0):
    m, lo, hi, n = study_stats.mean_ci([v[key] for v in vals], groups=[v["case"] for v in vals])
    if m is None:
        return "-"
    if n < CI_MIN_RUNS:
        return f"{m:.{nd}f} ({n} run{'s' if n > 1 else ''}: no interval)"
    return f"{m:.{nd}f} [{lo:.{nd}f}, {hi:.{nd}f}]"


def _edge_times(vals):
    """(times, censored) of the edge: a crack that never reaches it is censored at the run's end."""
    return ([v["edge_us"] if v["edge_us"] is not None else v["t_end_us"] for v in vals],
            [v["edge_us"] is None for v in vals])


def _km(vals):
    t, c = _edge_times(vals)
    med, lo, hi = study_stats.km_median_ci(t, c, groups=[v["case"] for v in vals])
    f = lambda v: "-" if v is None else f"{v:.1f}"   # noqa: E731
    reached = f"({sum(not x for x in c)}/{len(c)})"
    if len({v["case"] for v in vals}) < CI_MIN_RUNS:
        return med, f"{f(med)} {reached}"
    return med, f"{f(med)} [{f(lo)}, {f(hi) if hi is not None else 'beyond the run'}] {reached}"


def run_speeds(vals, key="window_speed", missing=0.0):
    """The run values of a metric, seeds in order: each run's mean over its cracks, a crack
    without a value counted as `missing` (the window speed: 0 m/s, slower than any measured; its
    tip's crack never grew past one horizon) or left out (missing None)."""
    x = [v[key] if v[key] is not None else missing for v in vals]
    return study_stats.run_means(x, groups=[v["case"] for v in vals])


JUMP_JOINED_MM = 10.0   # a single jump after the window this long joins a slow tip to the macro-crack


def half_speed(ref):
    """Half the reference's mean window speed: a crack below it does not run."""
    return 0.5 * np.mean([v["window_speed"] for v in ref if v["window_speed"] is not None])


def outcomes(vals, half):
    """Counts of the cracks' outcomes: running (window speed at least half the reference's),
    below half (arrested or shielded), of them jump-joined (a single jump of JUMP_JOINED_MM or
    more after the window joins the tip's path to the macro-crack), and no speed."""
    out = {"running": 0, "arrested": 0, "jump_joined": 0, "no_speed": 0}
    for v in vals:
        if v["window_speed"] is None:
            out["no_speed"] += 1
        elif v["window_speed"] >= half:
            out["running"] += 1
        elif v.get("late_jump_mm", 0.0) >= JUMP_JOINED_MM:
            out["jump_joined"] += 1
        else:
            out["arrested"] += 1
    return out


def outcome(v, half):
    """The outcome of one crack (outcomes' classes): running, arrested, jump_joined, no_speed."""
    return next(k for k, n in outcomes([v], half).items() if n)


SLOW = ("arrested", "jump_joined", "no_speed")   # tip-seeded outcomes whose runs are rerun, notch-seeded
FLANK_MM = 1.0      # a crack rooted more than this above the notch tip starts on the notch's flank


def root_height(folder, side):
    """The root's height above the notch tip [mm] at a notch-seeded run's end (root.txt), or None."""
    f = pathlib.Path(folder) / "root.txt"
    if not f.exists():
        return None
    rows = np.loadtxt(f, comments="#", ndmin=2)
    return float(1e3 * rows[-1, 2 if side == "L" else 3])


def measured(results, cell, vals, half):
    """The study's measurement of a configuration's cracks (cell: the owner of its runs). Every
    run tracks each notch's crack from a seed at the notch tip; a crack that runs so keeps its
    values (seeded along the whole notch the same crack is followed from the same root:
    pericrack.studies.tracker's check). A crack that does not (a SLOW outcome: arrested,
    jump-joined, no speed) may be a shielded stub at the tip while the notch's macro-crack started
    on a flank, so it takes the values of its run's rerun with the tracker seeded along the whole
    notch (TRACKER_SUB/<cell>/<case>, kw.in `tracker notch`), with "tip_outcome" (its tip-seeded
    outcome) and "root_mm" (its root's height above the notch tip). A crack whose rerun is not
    finished keeps its tip-seeded values, marked "rerun_missing" (the design decides nothing on
    it: decided())."""
    folder = pathlib.Path(results) / TRACKER_SUB / cell
    reruns, out = {}, []
    for v in vals:
        tip = outcome(v, half)
        if tip not in SLOW:
            out.append(v)
            continue
        if v["case"] not in reruns:
            reruns[v["case"]] = {n["side"]: n for n in crack_values(folder, [v["case"]])}
        n = reruns[v["case"]].get(v["side"])
        out.append(dict(v, tip_outcome=tip, rerun_missing=True) if n is None else
                   dict(n, case=v["case"], tip_outcome=tip, root_mm=root_height(folder / v["case"], v["side"])))
    return out


def notch_seeded(v):
    """True for a crack measured() took from its notch-seeded rerun."""
    return "tip_outcome" in v and not v.get("rerun_missing")


def slow_runs(results, plan, dx, seeds, half):
    """[(cell, config, case, deck vars, {side: tip-seeded crack value with its "outcome"})] of the
    runs of the plan's configurations (a shared run once, at its owner), seeds 1..seeds, holding
    a crack of a SLOW outcome: the runs measured() takes notch-seeded values from."""
    out = []
    for cell, cfg, vals in owned_values(results, plan, dx, seeds):
        out += [(cell, cfg, case, plan_vars(plan, cell), s)
                for case, s in by_run(dict(v, outcome=outcome(v, half)) for v in vals).items()
                if any(x["outcome"] in SLOW for x in s.values())]
    return out


def by_run(vals):
    """{case: {side: crack value}} of a configuration's crack values, in seed order."""
    out = {}
    for v in vals:
        out.setdefault(v["case"], {})[v["side"]] = v
    return out


def study_checks(results, reruns=False):
    """The resume checks of the study's runs (kw_worker.run_case_list's build and canon): the
    current build with its sources canonical under builds.json, each finished result's recorded
    build canonicalized alike; for the notch-seeded reruns (reruns) also its recorded deck
    (canon_params: reruns made before they recorded the study's deck recorded the current one)."""
    same = study_builds.load(results)
    out = {"build": lambda: study_builds.canonical_build(kw_worker.build_id(), same),
           "canon": study_builds.recorded_canon(same)}
    if reruns:
        out["canon_params"] = study_builds.recorded_deck_canon(study_builds.load_decks(results))
    return out


def study_deck(results):
    """The deck hash the study's runs record: the current deck's, or the earlier one it was shown
    to equal (check-build, decks.json)."""
    return study_builds.canonical_deck(kw_cases.deck_hash(), study_builds.load_decks(results))


def notch_cases(results, runs, dx, np_, deck=None, pair="peri/pmb/fast", extra_vars=None):
    """The worker cases rerunning runs ((cell, config, case, deck vars, ...), as slow_runs gives
    them) with the tracker seeded along the whole notch, into TRACKER_SUB/<cell>/<case>; the same
    deck, seed, pair and extra deck variables otherwise (deck: the hash recorded, default
    study_deck)."""
    deck = study_deck(results) if deck is None else deck
    return [c for cell, _, case, dvars, *_ in runs
            for c in kw_worker.case_list([case], dx, pathlib.Path(results) / TRACKER_SUB / cell, np_,
                                         pair=pair, deck_vars=dict(dvars, **(extra_vars or {}), tracker="notch"),
                                         deck=deck, prefix=f"{cell}/")]


def from_flank(vals, half):
    """How many of the cracks run from the notch's flank: measured() notch-seeded, rooted more than
    FLANK_MM above the notch tip, and running."""
    return sum(1 for v in vals if (v.get("root_mm") or 0.0) > FLANK_MM and outcome(v, half) == "running")


def _not_running(vals, half):
    """The fraction of cracks that do not run (below half the reference's speed or no speed), with
    a Wilson 95 % interval counted by runs (a run's two cracks one sample: effective n = runs)."""
    o = outcomes(vals, half)
    k, n = len(vals) - o["running"], len(vals)
    runs = len({v["case"] for v in vals})
    lo, hi = study_stats.wilson(k * runs / n, runs)
    return k, n, lo, hi


def _fmt_interval(d, lo, hi, nd=0):
    if d is None:
        return "-"
    if lo is None:
        return f"{d:+.{nd}f}"
    return f"{d:+.{nd}f} [{lo:+.{nd}f}, {hi:+.{nd}f}]"


def design_test(x, y, margins=study_design.MARGINS):
    """The design's evaluation of run values x against the reference's y, and for a pending
    configuration its current 95 % Welch interval."""
    e = study_design.evaluate(list(x), y, margins=margins, primary=margins[0])
    if e["pending"]:
        d, lo, hi = study_stats.welch_interval(x, y, 0.95)
        e.update(diff=d, lo=lo, hi=hi)
    return e


FIXED = (0.05, 0.05)   # a fixed-sample test's levels: two-sided 5 %, each one-sided test of equivalence 5 %


def fixed_test(x, y, margins=study_design.MARGINS):
    """The design's tests of run values x against y at a fixed sample, every run of both at the
    levels FIXED: for a contrast of two arms the design has finished (outside its looks)."""
    n = len(x)
    return dict(study_design.test_at(np.asarray(x, float), y, n, margins, lv={n: FIXED}), pending=False, n=n, N=n,
                fixed=True)


def secondary_test(primary, vals, sub, y, key, margins=study_design.MARGINS):
    """A metric other than the design's (the running cracks' speed, the time of the largest
    speed), tested at the look where the window speed stopped (its level, its first runs; the
    runs without a value left out; a fixed_test's levels for a fixed primary), or pending with
    the primary."""
    if primary["pending"]:
        x = run_speeds(sub, key, None)
        d, lo, hi = study_stats.welch_interval(x, y, 0.95)
        return dict(primary, diff=d, lo=lo, hi=hi)
    first = set(list(dict.fromkeys(v["case"] for v in vals))[:primary["n"]])
    x = run_speeds([v for v in sub if v["case"] in first], key, None)
    lv = {primary["look"]: FIXED} if primary.get("fixed") else None
    return dict(study_design.test_at(x, y, primary["look"], margins, lv=lv), pending=False, n=len(x), N=primary["N"])


def _interval_text(e, nd=0):
    """The effect and its interval: the design's at the look it stopped (its level), or the
    current 95 % interval of a pending configuration."""
    txt = _fmt_interval(e["diff"], e["lo"], e["hi"], nd)
    if e["lo"] is None:
        return txt
    return f"{txt} (95 %, {e['n']} runs)" if e["pending"] else f"{txt} ({100 * e['level']:.1f} %, {e['n']} runs)"


SAMPLES = (kw_cases.SAMPLE_US, 2 * kw_cases.SAMPLE_US)   # claim 3's margins: one and two samples [us]


def row(cell, cfg, vals, ref, fixed=False):
    """One table row (formatted columns, and the numbers the figures and the verdict table take:
    window-speed change [m/s], edge delay of the Kaplan-Meier median [us], the design's
    evaluations; fixed: a contrast of two finished arms, fixed_test at all their runs)."""
    runs = len({v["case"] for v in vals})
    half = half_speed(ref)
    o = outcomes(vals, half)
    k, n, lo, hi = _not_running(vals, half)
    edge, edge_txt = _km(vals)
    flank = from_flank(vals, half)
    speed = [v["window_speed"] if v["window_speed"] is not None else 0.0 for v in vals]
    m, mlo, mhi, _ = study_stats.mean_ci(speed, groups=[v["case"] for v in vals])
    r = {"cell": cell, "config": cfg, "n_runs": runs,
         "runs": f"{runs}", "outcomes": f"{o['running']} / {o['arrested']} / {o['jump_joined']} / {o['no_speed']}"
         + (f" ({flank} from a flank)" if flank else ""),
         "not_running": f"{k}/{n} [{100 * lo:.0f}, {100 * hi:.0f} %]",
         "window_speed": f"{m:.0f}" + (f" [{mlo:.0f}, {mhi:.0f}]" if runs >= CI_MIN_RUNS and mlo is not None else ""),
         "t_max": _ci(vals, "t_max_us", 1), "edge": edge_txt,
         "diff": "-", "v25": "-", "v50": "-", "running": "-", "t_max_diff": "-", "d_speed": None, "d_edge": None,
         "outcome_counts": o}
    if vals is ref:
        return r
    x, y = run_speeds(vals), run_speeds(ref)
    e = fixed_test(x, y) if fixed else design_test(x, y)
    # the running cracks (conditional on running: at least half the reference's mean speed)
    run_vals, run_ref = ([v for v in z if v["window_speed"] is not None and v["window_speed"] >= half]
                         for z in (vals, ref))
    er = secondary_test(e, vals, run_vals, run_speeds(run_ref, missing=None), "window_speed")
    et = secondary_test(e, vals, vals, run_speeds(ref, "t_max_us", None), "t_max_us", SAMPLES)
    ref_edge = km_median(*_edge_times(ref))
    r.update(diff=_interval_text(e), v25=study_design.label(e, study_design.MARGINS[0]),
             v50=study_design.label(e, study_design.MARGINS[1]),
             running=f"{_interval_text(er)} {study_design.label(er, study_design.MARGINS[0])}",
             t_max_diff=f"{_interval_text(et, 1)} {study_design.label(et, SAMPLES[0], 'us', ('earlier', 'later'))}",
             d_speed=e["diff"], d_edge=None if edge is None or ref_edge is None else edge - ref_edge,
             edge_beyond_run=edge is None, design=e, design_running=er, design_t_max=et)
    return r


def report_rows(results, seeds=20, dx=0.001, n_jitter=study_design.REF_RUNS, plan=None):
    results = pathlib.Path(results)
    plan = cells(dx) if plan is None else plan
    ref = reference_values(results, n_jitter, dx)
    rows = [row("reference (jittered)", "-", ref, ref)] if ref else []
    half = half_speed(ref) if ref else None
    vals = {}
    for cell, _, configs in plan:
        for cfg in configs:
            vals[cell, cfg] = (measured_values(results, cell, cfg, seeds, plan, dx, half) if ref else [])
            if vals[cell, cfg] and ref:
                rows.append(row(cell, cfg, vals[cell, cfg], ref))
    # the orientation contrast, in these rows "reference" meaning the second cell: across against
    # along the reference path, then each orientation against the same micro-cracks randomly
    # oriented where the plan holds that cell (tells their length apart from their orientation);
    # each arm stopped by the design, so the contrast is a fixed-sample test of all their runs
    names = [c[0] for c in plan]
    pairs = ([("orient_perpendicular", "orient_aligned", "")]
             if "orient_aligned" in names and "orient_perpendicular" in names else [])
    for o in (f"orient_{x}" for x in ORIENTS):
        rnd = random_counterpart(plan, o) if o in names else None
        if rnd:
            pairs.append((o, rnd, " (random)"))
    for a, b, tag in pairs:
        x, y = vals[a, "density_1.00"], vals[b, "density_1.00"]
        if x and y:
            rows.append(row(f"{a} against {b}{tag}", "density_1.00", x, y, fixed=True))
    return rows


def random_counterpart(plan, cell):
    """The plan's cell whose micro-cracks are an orientation cell's, randomly oriented; None
    where the plan lacks it."""
    want = {k: v for k, v in plan_vars(plan, cell).items() if k != "mcorient"}
    return next((c for c, v, _ in plan if v == want), None)


COLUMNS = [("cell", "cell"), ("config", "config"), ("runs", "runs"),
           ("outcomes", "cracks: running / arrested / jump-joined / no speed"),
           ("not_running", "not running [95 % CI]"),
           ("window_speed", "speed 52.2-91.4 us, all cracks (no speed: 0) [m/s], mean [95 % CI]"),
           ("diff", "difference to reference [m/s] [interval] (level, runs)"),
           ("v25", "verdict +-25 m/s"), ("v50", "verdict +-50 m/s"),
           ("running", "running cracks only (conditional): difference [m/s], verdict +-25 m/s"),
           ("t_max", "t of max speed [us], mean [95 % CI]"),
           ("t_max_diff", "its difference to reference [us] (claim 3), verdict +-4.35 us"),
           ("edge", "edge [us], KM median [95 % CI] (reached)")]


# the verdict table: per factorial cell, each claim's configuration(s) (claim 2: the sparse ones)
CLAIMS = [("1", "micro-cracks slow the macro-crack", ["density_1.00"], "design", "window speed"),
          ("2", "few micro-cracks change nothing", ["density_0.75", "area_A1"], "design", "window speed"),
          ("3", "the time of the largest speed is delayed", ["density_1.00"], "design_t_max", "t of max speed")]
SHORT = {"density_0.75": "0.75n0", "density_1.00": "n0", "density_1.25": "1.25n0", "area_A1": "A1", "area_A2": "A2"}


def row_id(claim, cell, cfg):
    """A verdict row's name, e.g. 1/L5_R15 (claims 1 and 3: the n0 configuration) or 2/L2_R15/A1."""
    return f"{claim}/{cell}" if claim != "2" else f"{claim}/{cell}/{SHORT[cfg]}"


def verdict_rows(rows):
    """One row per claim and factorial cell (claim 2: per sparse configuration): the effect with
    the design's interval, the test, the verdict at each margin (speeds: MARGINS; claim 3: one
    and two samples)."""
    by = {(r["cell"], r["config"]): r for r in rows if r.get("design")}
    out = []
    for claim, what, cfgs, key, metric in CLAIMS:
        for cell in (f"{ln}_{zn}" for ln in LENGTHS for zn in ZONES):
            for cfg in cfgs:
                r = by.get((cell, cfg))
                if r is None:
                    continue
                e = r[key]
                unit, nd = ("us", 1) if claim == "3" else ("m/s", 0)
                margins = SAMPLES if claim == "3" else study_design.MARGINS
                words = ("earlier", "later") if claim == "3" else ("slower", "faster")
                test = (f"pending: next look at {e['next']} seeds" if e["pending"] else
                        f"Welch t, O'Brien-Fleming look at {e['look']} seeds")
                out.append({"id": row_id(claim, cell, cfg), "claim": claim, "cell": cell, "config": cfg,
                            "metric": f"{metric} [{unit}]", "effect": _interval_text(e, nd), "test": test,
                            "verdicts": [study_design.label(e, m, unit, words) for m in margins],
                            "margins": [f"+-{m:g} {unit}" for m in margins]})
    return out


def verdict_table(vrows):
    """The verdict table's markdown lines."""
    head = ["row", "claim", "configuration", "effect against the reference [interval] (level, runs)", "test",
            "verdict, margin 25 m/s (4.35 us)", "verdict, margin 50 m/s (8.7 us)"]
    return markdown(head, [[v["id"], v["claim"], f"{v['cell']} {SHORT[v['config']]}", f"{v['metric']}: {v['effect']}",
                            v["test"], *v["verdicts"]] for v in vrows])


def reference_spread(ref):
    """The reference runs' spread [m/s]: sample sd of the run values with every run, without
    the farthest run from the median, and the robust 1.4826 x median absolute deviation."""
    x = run_speeds(ref)
    far = int(np.argmax(np.abs(x - np.median(x))))
    rest = np.delete(x, far)
    return {"n": len(x), "sd": float(np.std(x, ddof=1)), "outlier": f"j{far + 1}", "outlier_value": float(x[far]),
            "sd_without": float(np.std(rest, ddof=1)), "mean": float(np.mean(x)), "mean_without": float(np.mean(rest)),
            "mad_sd": float(1.4826 * np.median(np.abs(x - np.median(x)))), "median": float(np.median(x))}


TRACKER_SUB = "tracker-notch"   # the reruns of pericrack.studies.tracker: not the study's runs


def study_cost(results):
    """(finished runs, their summed worker wall time [s]) under the study folder (the tracker's
    reruns in TRACKER_SUB left out)."""
    results, walls = pathlib.Path(results), []
    for f in results.glob("**/result.json"):
        if f.relative_to(results).parts[0] == TRACKER_SUB:
            continue
        r = json.loads(f.read_text())
        if r.get("status") == "ok":
            walls.append(float(r.get("wall_s", 0.0)))
    return len(walls), sum(walls)


def outcome_totals(results, seeds=20, dx=0.001, n_jitter=study_design.REF_RUNS, plan=None):
    """outcomes() of the study's measurement summed over the plan's runs (a shared run once); the
    runs holding a crack without a speed; the cracks measured notch-seeded (measured()), those of
    them running from a flank, and those whose rerun is missing."""
    results = pathlib.Path(results)
    plan = cells(dx) if plan is None else plan
    half = half_speed(reference_values(results, n_jitter, dx))
    tot = {"cracks": 0, "running": 0, "arrested": 0, "jump_joined": 0, "no_speed": 0, "notch_seeded": 0,
           "from_flank": 0, "rerun_missing": 0}
    runs = set()
    for cell, _, vals in owned_values(results, plan, dx, seeds, half):
        for k, v in outcomes(vals, half).items():
            tot[k] += v
        tot["cracks"] += len(vals)
        tot["notch_seeded"] += sum(map(notch_seeded, vals))
        tot["rerun_missing"] += sum(bool(v.get("rerun_missing")) for v in vals)
        tot["from_flank"] += from_flank(vals, half)
        runs |= {(cell, v["case"]) for v in vals if v["window_speed"] is None}
    tot["no_speed_runs"] = len(runs)
    return tot


def report_table(rows, cost=None, spread=None, totals=None):
    lines = verdict_table(verdict_rows(rows)) + [""]
    if totals is not None:
        t = totals
        lines += [f"Cracks of the configurations (a shared run once): {t['cracks']}; running {t['running']} "
                  f"({t['from_flank']} of them from a flank), arrested {t['arrested']}, jump-joined {t['jump_joined']} "
                  f"(below half the reference's speed: {t['arrested'] + t['jump_joined']}), no speed {t['no_speed']} "
                  f"(in {t['no_speed_runs']} runs). Measured with the tracker along the whole notch: "
                  f"{t['notch_seeded']} (every crack that does not run from the tip seed)"
                  + (f"; {t['rerun_missing']} still wait for that rerun" if t["rerun_missing"] else "") + ".", ""]
    if spread is not None:
        lines += [f"Reference ({spread['n']} runs): window speed mean {spread['mean']:.1f} m/s, "
                  f"sd {spread['sd']:.1f} m/s; "
                  f"without {spread['outlier']} ({spread['outlier_value']:.1f} m/s) mean {spread['mean_without']:.1f}, "
                  f"sd {spread['sd_without']:.1f} m/s; robust (1.4826 x MAD about the median {spread['median']:.1f}) "
                  f"{spread['mad_sd']:.1f} m/s.", ""]
    lines += markdown([h for _, h in COLUMNS], [[r[k] for k, _ in COLUMNS] for r in rows])
    if cost is not None:
        lines += ["", f"{cost[0]} finished runs in the study folder, {cost[1] / 3600:.2f} h of worker wall time "
                  f"({cost[1] / max(cost[0], 1):.0f} s per run)."]
    return "\n".join(lines) + "\n"


def _runs(results, cell, cfg, seeds, plan, dx, half):
    """[(crack_speed.load_path series, dx)] of both cracks of every finished seed, as the study
    measures them (measured(): a slow crack's path from its notch-seeded rerun)."""
    oc = owner(cell, cfg, plan, dx)[0]
    out = []
    for v in measured_values(results, cell, cfg, seeds, plan, dx, half):
        sub = TRACKER_SUB if notch_seeded(v) else ""
        out.append(crack_paths(pathlib.Path(results) / sub / oc / v["case"], dx)["LR".index(v["side"])])
    return out


def figures(results, out, seeds=20, dx=0.001, n_jitter=study_design.REF_RUNS, plan=None, rows=None):
    """Per cell: <cell>_speed.png (the density and zone-area series as the paper's Figs. 9 and
    12, median and 25-75 % band of the continuous speed over both cracks of every seed, the
    jittered references as the reference; a slow crack's path from its notch-seeded rerun),
    <cell>_damage_91.4us.png (seed 1 of each
    configuration, reference j1); over the cells: effect_map.png (change of the mean window
    speed and delay of the Kaplan-Meier median edge time against the references, over
    micro-crack length x count, one column per zone). Returns the paths."""
    results, out = pathlib.Path(results), pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    plan = cells(dx) if plan is None else plan
    ref_dirs = [results / "reference" / f"j{k}" / "reference" for k in range(1, n_jitter + 1)]
    ref = [c for d in ref_dirs for c in crack_paths(d, dx)]
    half = half_speed(reference_values(results, n_jitter, dx))
    paths = []
    for cell, _, configs in plan:
        runs = {"reference": ref}
        runs.update({cfg: r for cfg in configs for r in [_runs(results, cell, cfg, seeds, plan, dx, half)] if r})
        if len(runs) < 2:
            continue
        series = {f"{cell}: {title}": [(kw_cases.paper_label(g, title), runs[g]) for g in gs]
                  for title, gs in kw_cases.series_groups(list(runs)).items()}
        p = out / f"{cell}_speed.png"
        kw_figures.speed_series(series, p, kw_cases.WINDOW, c_r=kw_cases.RAYLEIGH_STEEL)
        paths.append(p)
        panels = [("reference (j1), 91.35 us", damage_map(ref_dirs[0]))]
        panels += [(f"{cell} {kw_cases.paper_label(cfg)} seed 1, 91.35 us", damage_map(results / o[0] / f"{o[2]}_s1"))
                   for cfg in configs for o in [owner(cell, cfg, plan, dx)]]
        panels = [x for x in panels if x[1] is not None]
        if panels:
            p = out / f"{cell}_damage_91.4us.png"
            kw_figures.damage_maps(panels, p)
            paths.append(p)
    rows = report_rows(results, seeds, dx, n_jitter, plan) if rows is None else rows
    p = effect_map(rows, out / "effect_map.png")
    return paths + ([p] if p else [])


def effect_map(rows, out):
    """Change of the window speed [m/s] and edge delay [us] over length (rows) x count (columns),
    one panel pair per zone; a cell that has not run is blank. None when no row has a value."""
    grid = {}
    for r in rows:
        parts = r["cell"].split("_")
        if len(parts) == 2 and parts[0] in LENGTHS and parts[1] in ZONES and r["config"] in COUNT:
            grid[(parts[0], parts[1], r["config"])] = r
    if not grid:
        return None
    plt = kw_figures._plt()
    cfgs = sorted(COUNT, key=COUNT.get)
    lens = list(LENGTHS)
    fig, axs = plt.subplots(2, len(ZONES), figsize=(4.6 * len(ZONES), 5.4), squeeze=False, constrained_layout=True)
    for j, zone in enumerate(ZONES):
        for i, (key, label, lim) in enumerate([("d_speed", "change of window speed [m/s]", 500.0),
                                               ("d_edge", "delay of the edge time [us]", 30.0)]):
            ax = axs[i][j]
            img = np.full((len(lens), len(cfgs)), np.nan)
            for a, ln in enumerate(lens):
                for b, cfg in enumerate(cfgs):
                    r = grid.get((ln, zone, cfg))
                    if r is None or r["n_runs"] < CI_MIN_RUNS:
                        continue
                    v, txt = r[key], None
                    if v is not None:
                        txt = f"{v:+.0f}"
                    elif key == "d_edge" and r.get("edge_beyond_run"):
                        v, txt = lim, "median\nbeyond\nthe run"   # fewer than half reach the edge
                    if txt is not None:
                        img[a, b] = v
                        dark = (-v if key == "d_speed" else v) < 0.6 * lim
                        ax.text(b, a, f"{txt}\n({r['n_runs']})", ha="center", va="center", fontsize=7,
                                color="white" if dark else "black")
            sign = -1 if key == "d_speed" else 1
            im = ax.imshow(sign * img, cmap=kw_figures.CMAP, vmin=0, vmax=lim, origin="lower", aspect="auto")
            ax.set_xticks(range(len(cfgs)), [f"{kw_cases.paper_label(c)}\n{COUNT[c]:.2f} N0" for c in cfgs], fontsize=7)
            ax.set_yticks(range(len(lens)), [f"{LENGTHS[ln] * 1e3:g} mm" for ln in lens], fontsize=7)
            ax.set_title(f"zone x{ZONES[zone]} (A0 {15 * ZONES[zone]} mm): {label}", fontsize=8)
            ax.set_xlabel("configuration (micro-cracks per tip; N0: A0's count at n0 in this zone)", fontsize=7)
            ax.set_ylabel("micro-crack length", fontsize=7)
            cb = fig.colorbar(im, ax=ax, shrink=0.85)
            cb.set_label(("slowing" if key == "d_speed" else "delay") + " (runs in brackets)", fontsize=7)
    fig.savefig(out, dpi=160)
    plt.close(fig)
    return out


def owned_values(results, plan, dx, seeds=20, half=None):
    """(cell, config, crack values) of every configuration that runs (a shared one once, at its
    owner), seeds 1..seeds: the study's measurement (measured()) with half, the reference's half
    speed; without it the tip-seeded values (cell_values)."""
    for cell, _, configs in plan:
        for cfg in configs:
            if owner(cell, cfg, plan, dx)[::2] == (cell, cfg):
                vals = cell_values(results, cell, cfg, seeds, plan, dx)
                yield cell, cfg, vals if half is None else measured(results, cell, vals, half)


def still_needed(results, dx=0.001, n_jitter=study_design.REF_RUNS, plan=None):
    """Per configuration that runs (the owner of shared runs): (cell, config, seeds finished, the
    design's state (with the cracks still waiting for their notch-seeded rerun: `run` makes them
    before the design decides), the seeds the next look needs, the seeds at most)."""
    results = pathlib.Path(results)
    plan = cells(dx) if plan is None else plan
    ref = reference_values(results, n_jitter, dx)
    y = run_speeds(ref)
    out = []
    for cell, cfg, vals in owned_values(results, plan, dx, study_design.LOOKS[-1], half_speed(ref)):
        done = sorted(int(c.rsplit("_s", 1)[1]) for c in {v["case"] for v in vals})
        e = study_design.evaluate(list(run_speeds(vals)), y) if len(done) > 1 else {
            "pending": True, "n": len(done), "next": study_design.LOOKS[0]}
        todo = [k for k in range(1, study_design.LOOKS[-1] + 1) if k not in done]
        nxt = [k for k in todo if k <= e["next"]] if e["pending"] else []
        state = f"pending ({len(done)} of {study_design.LOOKS[-1]})" if e["pending"] else f"stopped at {e['n']} seeds"
        wait = sum(bool(v.get("rerun_missing")) for v in vals)
        state += f", provisionally: {wait} crack(s) wait for the notch-seeded rerun" if wait else ""
        out.append((cell, cfg, len(done), state, nxt, todo if e["pending"] else []))
    return out


def _seeds(ks):
    if not ks:
        return "-"
    return f"{ks[0]}-{ks[-1]}" if ks == list(range(ks[0], ks[-1] + 1)) else ",".join(map(str, ks))


def plan_table(needed):
    """The plan's lines: per configuration the design's state and the seeds still to run."""
    lines = markdown(["cell", "config", "seeds finished", "design", "next look needs seeds", "at most seeds"],
                     [[c, k, n, st, f"{_seeds(a)} ({len(a)})", f"{_seeds(b)} ({len(b)})"]
                      for c, k, n, st, a, b in needed])
    na, nb = sum(len(x[4]) for x in needed), sum(len(x[5]) for x in needed)
    return lines + ["", f"{sum(bool(x[4]) for x in needed)} of {len(needed)} configurations pending: {na} runs to "
                        f"their next look, {nb} at most (to {study_design.LOOKS[-1]} seeds each)."]


def plan_text(results, dx=0.001, n_jitter=study_design.REF_RUNS, plan=None):
    """plan_table of the finished runs, and the references' count."""
    n_ref = len({v["case"] for v in reference_values(results, n_jitter, dx)})
    return "\n".join(plan_table(still_needed(results, dx, n_jitter, plan))
                     + [f"Reference: {n_ref} of the design's {study_design.REF_RUNS} runs finished."]) + "\n"


PLAN_BEGIN = "<!-- begin: plan (/usr/bin/python3 -m pericrack study microcrack plan, its table) -->"
PLAN_END = "<!-- end: plan -->"
ERRORS_BEGIN = ("<!-- begin: error-rates (/usr/bin/python3 -m pericrack study microcrack errors "
                "--page docs/microcracks.md) -->")
ERRORS_END = "<!-- end: error-rates -->"


def measured_spreads(results, dx=0.001, n_jitter=study_design.REF_RUNS, plan=None):
    """(run sds [m/s] to simulate at, the reference's sd): the pooled run sd of the configurations
    whose every crack runs, and the median run sd over all configurations (the mixtures)."""
    results = pathlib.Path(results)
    plan = cells(dx) if plan is None else plan
    ref = reference_values(results, n_jitter, dx)
    half = half_speed(ref)
    clean, allsd = [], []
    for _, _, vals in owned_values(results, plan, dx, study_design.LOOKS[-1], half):
        x = run_speeds(vals)
        if len(x) < 2:
            continue
        allsd.append(float(np.std(x, ddof=1)))
        if outcomes(vals, half)["running"] == len(vals):
            clean.append((len(x) - 1, float(np.var(x, ddof=1))))
    pooled = float(np.sqrt(sum(d * v for d, v in clean) / sum(d for d, _ in clean)))
    return [pooled, float(np.median(allsd))], float(np.std(run_speeds(ref), ddof=1))


def error_rates_text(results, dx=0.001, n_jitter=study_design.REF_RUNS, trials=2000, seed=1):
    sds, ref_sd = measured_spreads(results, dx, n_jitter)
    rows = study_design.error_rates(sds, ref_sd, trials=trials, seed=seed)
    lines = [f"Run sds simulated: {sds[0]:.1f} m/s (pooled over the configurations whose every crack runs) and "
             f"{sds[1]:.1f} m/s (the median over all configurations, no-speed cracks at 0 m/s).", ""]
    return "\n".join(lines + study_design.error_table(rows, trials, seed, ref_sd)) + "\n"


PAGE_BEGIN, PAGE_END = "<!-- BEGIN study table: tools/microcrack_study.py report -->", "<!-- END study table -->"


def write_into_page(page, text):
    """Replace the text between the page's study-table markers with text (ValueError naming the
    page when it lacks them)."""
    replace_section(page, PAGE_BEGIN, PAGE_END, text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--results", default=str(ARCHIVE),
                        help="study folder (one sub-folder per cell, reference/j<k>; default: the repository's "
                             "studies/microcracks)")
    common.add_argument("--seeds", type=int, default=20, help="most seeds per configuration (default 20)")
    common.add_argument("--dx", type=float, default=0.001, help="lattice spacing [m] (default 0.001)")
    common.add_argument("--jitter", type=int, default=study_design.REF_RUNS,
                        help=f"perturbed reference runs (default {study_design.REF_RUNS})")
    common.add_argument("--cells", help="comma-separated cells to run or report, in this order (default: all)")
    p = sub.add_parser("run", parents=[common], help="run what is not finished (resumable)")
    p.add_argument("--np", dest="np_", type=int,
                   help="MPI ranks per case (default: serial runs side by side, as many as the cores, where a batch "
                        "holds that many, else one run on all the cores: the layout with more runs per hour, "
                        "pericrack.run.worker.layout); the study's archive was run with --np 2")
    p.add_argument("--round", type=int, default=5, help="seeds per round; the design looks at 10, 15, 20 (default 5)")
    p.add_argument("--min-seeds", type=int, default=10, help="seeds before a configuration may stop (default 10)")
    p.add_argument("--nsample", type=int, default=27, help="4.35 us samples per run (default 27)")
    p.add_argument("--accept-build", action="store_true",
                   help="keep finished runs of another plugin build (other sources) as finished")
    p.add_argument("--engine", help="where the cases run: local (this machine, the default) or dask:ADDRESS (a dask.distributed scheduler; pericrack.run.engines)")
    p = sub.add_parser("report", parents=[common], help="the table from the finished runs")
    p.add_argument("--out", help="folder for table.md, rows.json and the figures (default: print the table only)")
    p.add_argument("--page", help="also write the tables into this page, between its study-table markers, and "
                                  "the plan (and the error rates) into their blocks")
    p.add_argument("--no-errors", dest="errors", action="store_false",
                   help="with --page: leave the error-rates block as it is (the simulation takes about a minute)")
    sub.add_parser("plan", parents=[common], help="list the cells, and the seeds each configuration still needs "
                                                   "under the design (from the finished runs)")
    p = sub.add_parser("errors", parents=[common],
                       help="simulated error rates of the design at the measured run spreads")
    p.add_argument("--trials", type=int, default=2000, help="simulated studies per line (default 2000)")
    p.add_argument("--seed", type=int, default=1, help="generator seed (default 1)")
    p.add_argument("--page", help="also write the table into this page, between its error-rates markers")
    p = sub.add_parser("check-build", parents=[common],
                       help="rerun archived runs with this plugin; if they come out the same, record its sources "
                            "in the study's builds.json so that the study resumes with it")
    p.add_argument("--runs", default=",".join(CHECK_RUNS),
                   help=f"comma-separated run folders of the study to rerun (default {','.join(CHECK_RUNS)})")
    p.add_argument("--np", dest="np_", type=int, default=2, help="MPI ranks per run (default 2)")
    p.add_argument("--scratch", help="folder for the reruns (default: a new temporary folder)")
    a = ap.parse_args(argv)
    try:
        plan = select(cells(a.dx), a.cells)
    except ValueError as e:
        ap.error(f"--cells: {e}")
    if a.cmd == "plan":
        for cell, dvars, configs in plan:
            print(cell, dvars, ", ".join(configs), f"seeds 1-{a.seeds}")
        print("reference impact speeds [m/s]:", ", ".join(f"{v:.4f}" for v in jitters(a.jitter)))
        print()
        print(plan_text(a.results, a.dx, a.jitter, plan))
        return 0
    if a.cmd == "errors":
        publish(error_rates_text(a.results, a.dx, a.jitter, a.trials, a.seed), a.page, ERRORS_BEGIN, ERRORS_END,
                ap.error)
        return 0
    if a.cmd == "check-build":
        try:
            ok = check_build(a.results, [r for r in a.runs.split(",") if r], a.np_, a.scratch)
        except RuntimeError as e:
            ap.error(str(e))
        return 0 if ok else 1
    if a.cmd == "run":
        try:
            run(a.results, a.seeds, a.dx, a.np_, n_jitter=a.jitter, rnd=a.round, min_seeds=a.min_seeds,
                nsample=a.nsample, plan=plan, accept_build=a.accept_build, engine=a.engine)
        except RuntimeError as e:
            hint = ("; or, after a plugin change meant to keep every result, `check-build` (reruns archived runs "
                    "and records the build if they come out the same)") if "another build" in str(e) else ""
            ap.error(str(e) + hint)
        return 0
    rows = report_rows(a.results, a.seeds, a.dx, a.jitter, plan=plan)
    text = report_table(rows, study_cost(a.results), reference_spread(reference_values(a.results, a.jitter, a.dx)),
                        outcome_totals(a.results, a.seeds, a.dx, a.jitter, plan))
    print(text)
    if a.out:
        out = pathlib.Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "table.md").write_text(text)
        (out / "rows.json").write_text(json.dumps(rows, indent=1) + "\n")
        for p in figures(a.results, out, a.seeds, a.dx, a.jitter, plan, rows):
            print("wrote", p)
    if a.page:
        try:
            write_into_page(a.page, text)
            replace_section(a.page, PLAN_BEGIN, PLAN_END, plan_text(a.results, a.dx, a.jitter, plan))
            if a.errors:
                replace_section(a.page, ERRORS_BEGIN, ERRORS_END, error_rates_text(a.results, a.dx, a.jitter))
            from . import tracker     # its reruns of this study's slow cracks, where the page has the block
            tracked = tracker.BEGIN in pathlib.Path(a.page).read_text()
            if tracked:
                replace_section(a.page, tracker.BEGIN, tracker.END, tracker.report_text(a.results, a.dx))
        except (OSError, ValueError) as e:
            ap.error(f"--page: {e}")
        print("wrote the tables, the plan" + (", the error rates" if a.errors else "")
              + (", the tracker's reruns" if tracked else "") + " into", a.page)
    return 0
