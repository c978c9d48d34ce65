"""Which crescent pattern delays the crack as the paper reports (its Sec. 3.1, Fig. 5: the crack
reaches the edge at 95.7 instead of 91.4 us, at 1188 instead of 1345 m/s)? The variants of
pericrack.cases.crescent at 1 mm, each against the reference run of the same build.

    /usr/bin/python3 -m pericrack study crescent gen            # crescents/*.in from the generator
    /usr/bin/python3 -m pericrack study crescent path FOLDER    # crescents/reference_path.txt from a
                                                               # finished 1 mm reference run's folder
    /usr/bin/python3 -m pericrack study crescent run    [--results DIR] [--np 2] [--variants A,B]
    /usr/bin/python3 -m pericrack study crescent report [--results DIR] [--page PAGE] [--out FOLDER]
    /usr/bin/python3 -m pericrack study crescent check-build   # after a plugin or deck change
                                                               # (as the micro-crack study's; check())
    (DIR: default studies/crescent, the study's folder in the repository)

Runs: DIR/reference (no micro-cracks), DIR/arcs (the arcs pattern about the tip, `-var crescent
arcs`), DIR/<variant>. The deck's default crescent is one of the variants (DEFAULT, read from
kw.in): the one closest to the paper. The patterns have no random element, so each is one run.
The model's own run-to-run spread: the ROBUST variants closest to the paper (by score, from
those runs) and the reference run again at the micro-crack study's first JITTERS perturbed
impact speeds (DIR/<pattern>/j<k>), each variant compared with the reference at the same speed.
A variant *matches* the paper when
  delay   its paper-definition edge time is later than the reference's by one sample (4.35 us;
          the paper: +4.3 us, and its Fig. 6b shows the crack short of the edge at 91.4 us),
          both cracks (a crack that never reaches the edge does not match)
  speed   its init-edge speed differs from the reference's by -12 % +- 5 points (paper: 1188
          against 1345 m/s, -11.7 %), both cracks
"""
import argparse
import json
import math
import pathlib

import numpy as np

from .. import ROOT
from ..analysis.files import read_local
from ..analysis.results import load_results
from ..cases import crescent as geo
from ..cases import kw as kw_cases
from ..cases.kw import SAMPLE_US, crescent_include
from ..output import figures as kw_figures
from ..output.tables import markdown, replace_section
from ..run.worker import run_cases
from . import builds as study_builds
from .microcrack import check_build, damage_map, jitters, keep_layer
from ..run import worker as kw_worker

ARCHIVE = ROOT / "studies" / "crescent"
PAPER = {"edge_delay_us": 95.7 - 91.4, "speed_change": 1188.0 / 1345.0 - 1.0}
SPEED_TOL = 0.05           # +- 5 points of the relative speed change
PAGE_BLOCK = "crescent-variants"
MAP_PANELS = 6             # reference, arcs, the best variants
ARCS = "arcs"              # the arcs pattern about the tip (crescents/arcs.in), not a variant name
DEFAULT = kw_cases.default_crescent()      # the deck's default crescent (kw.in)
ROBUST, JITTERS = 2, 3     # the closest variants, rerun at this many perturbed impact speeds


def write_includes(names=None, echo=print):
    """crescents/<variant>.in for every variant (or those named); their cracks' least gap checked."""
    path = geo.read_path()
    geo.DIR.mkdir(parents=True, exist_ok=True)
    for n in names or geo.variant_names():
        segs, dropped = geo.segments(n, path)
        gap = geo.least_gap(segs)
        if gap < geo.CLEAR:
            raise RuntimeError(f"crescent variant {n}: two cracks {gap * 1e3:.2f} mm apart, below {geo.CLEAR * 1e3:g} mm")
        (geo.DIR / f"{n}.in").write_text(crescent_include(segs, geo.header(n)))
        echo(f"[crescent] {n}: {len(segs)} cracks per tip ({dropped} too close to the slot or a side), "
             f"least gap {gap * 1e3:.2f} mm")


def write_path(folder, out=geo.PATH_FILE):
    """The reference path file from a finished reference run: its right crack's path at 91.35 us
    (dump pathR.<step>.txt at the damage-map time), as offsets from the right seed."""
    folder = pathlib.Path(folder)
    res = json.loads((folder / "result.json").read_text())
    step = int(round(21 * res["steps_per_sample"]))           # 21 samples = 91.35 us
    sx, sy = res["seeds"]["R"]
    pts = sorted(read_local(folder / f"pathR.{step}.txt").tolist(), key=lambda p: p[3])    # by arc length
    body = [f"# The right crack's path of the Kalthoff-Winkler reference at dx {res['params']['dx']:g} m, "
            f"91.35 us (compute crack/tip's polyline,",
            f"# dump pathR.{step}.txt), as offsets [m] from the right seed ({sx:g}, {sy:g}); "
            "`python3 -m pericrack study crescent path FOLDER`.",
            "# dx dy arc"]
    body += [f"{x - sx:.6e} {y - sy:.6e} {a:.6e}" for x, y, _, a in pts]
    pathlib.Path(out).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(out).write_text("\n".join(body) + "\n")
    return out


def folders(results, variants):
    results = pathlib.Path(results)
    return [("reference", results / "reference", "reference", None), (ARCS, results / ARCS, "crescent", {"crescent": ARCS})] + \
        [(v, results / v, "crescent", {"crescent": v}) for v in variants]


# check-build reruns these (no micro-cracks, and the arcs pattern) after a plugin or deck change
CHECK_RUNS = ("reference/reference", f"{ARCS}/crescent")


def archived_runs(results=ARCHIVE):
    """Every finished run folder of the study (relative to results), moved-aside ones left out."""
    results = pathlib.Path(results)
    return sorted(str(f.parent.relative_to(results)) for f in results.rglob("result.json")
                  if not any(".old-" in part for part in f.relative_to(results).parts))


def check(results=ARCHIVE, np_=2, scratch=None, echo=print):
    """check-build of the study: reruns CHECK_RUNS (microcrack.check_build). The variants' decks
    are the files the reruns read plus each variant's own include crescents/NAME.in. When the
    reruns come out the same under a changed deck, the files in common changed without changing
    a result, and the variants' includes did not change (their hash is of the same bytes; the
    includes are checked against their generator by the tests): so every other archived run's
    current deck is recorded as giving its archived deck's results too (inferred, not rerun),
    and `run` resumes without rerunning them."""
    return check_build(pathlib.Path(results), CHECK_RUNS, np_, scratch, echo=echo,
                       infer=[r for r in archived_runs(results) if r not in CHECK_RUNS])


def _deck(results):
    """The deck hash a run of (case, deck vars) records: its current one, or the earlier one the
    study's builds.json shows to give the same results (so archived runs are reused)."""
    same = study_builds.load_decks(results)
    return lambda case, dvars: study_builds.canonical_deck(kw_cases.case_deck(case, dvars), same)


def _build(results):
    """The study's build check, (current build, canon of a recorded one): plugin sources its
    builds.json shows to give the same results count as the archived runs' (pericrack.studies.builds,
    `check-build`)."""
    same = study_builds.load(results)
    return lambda: study_builds.canonical_build(kw_worker.build_id(), same), study_builds.recorded_canon(same)


def run(results=ARCHIVE, variants=None, dx=0.001, np_=2, pair="peri/pmb/fast", echo=print, accept_build=False):
    """Run what is not finished (one run per pattern, resumable)."""
    (build, canon), deck = _build(results), _deck(results)
    for name, d, case, dvars in folders(results, variants or geo.variant_names()):
        run_cases([case], dx=dx, results=d, np_=np_, jobs=1, pair=pair, deck_vars=dvars, echo=echo,
                  accept_build=accept_build, build=build, deck=deck(case, dvars), canon=canon)
        keep_layer(d / case)


def closest(rs, k=ROBUST):
    """The k variants closest to the paper (score), from the single runs: the ones rerun at the
    perturbed impact speeds."""
    return [r["variant"] for r in sorted((r for r in rs if "L_mm" in r and score(r) < math.inf), key=score)[:k]]


def run_jittered(results=ARCHIVE, variants=(), n=JITTERS, dx=0.001, np_=2, pair="peri/pmb/fast", echo=print,
                 accept_build=False):
    """The reference and each named variant again at the micro-crack study's first n perturbed
    impact speeds (pericrack.studies.microcrack.jitters): DIR/<pattern>/j<k>."""
    results, (build, canon), deck = pathlib.Path(results), _build(results), _deck(results)
    for k, v in enumerate(jitters(n), 1):
        for name, d, case, dvars in [f for f in folders(results, variants) if f[0] != ARCS]:
            dv = {**(dvars or {}), "vimp": v}
            run_cases([case], dx=dx, results=d / f"j{k}", np_=np_, jobs=1, pair=pair, deck_vars=dv, echo=echo,
                      accept_build=accept_build, build=build, deck=deck(case, dv), canon=canon)


def jittered_rows(results=ARCHIVE, variants=(), n=JITTERS):
    """Per variant: its rows against the reference at the same perturbed impact speed, k = 1..n
    (only pairs where both runs are finished)."""
    results, out = pathlib.Path(results), {}
    refs = {}
    for k in range(1, n + 1):
        ref = load_results(["reference"], results / "reference" / f"j{k}")["reference"]
        if ref.get("status") == "ok":
            refs[k] = row_of("reference", ref, ref["path_metrics"])
    for name in variants:
        pairs = []
        for k, r0 in refs.items():
            var = load_results(["crescent"], results / name / f"j{k}")["crescent"]
            if var.get("status") == "ok":
                pairs.append(row_of(name, var, var["path_metrics"], r0))
        out[name] = pairs
    return out


def _both(m, key):
    vals = [m[s].get(key) for s in "LR"]
    return None if any(v is None for v in vals) else float(np.mean(vals))


def row_of(name, res, pm, ref=None):
    """A pattern's numbers (both cracks: mean of the two; None where a crack lacks the event)."""
    m = res["metrics"]
    row = {"variant": name, "cracks": (res.get("microcracks") or {}).get("cracks"),
           "init_us": _both(m, "pd_initiation_us"), "edge_us": _both(m, "pd_edge_us"),
           "edge_both": all(m[s].get("pd_edge_us") is not None for s in "LR"),
           "speed": _both(m, "pd_avg_speed"), "window": _both(m, "pd_window_speed"),
           "path": None if pm is None else _both(pm, "window_speed"), "angle": _both(m, "pd_angle_deg")}
    if name not in ("reference", ARCS):
        length, reach, direction, gap = geo.parse(name)
        row.update(L_mm=length * 1e3, reach_mm=reach * 1e3, direction=direction, gap_mm=gap * 1e3)
    if ref is not None:
        for k in ("speed", "window", "path"):
            row[f"d_{k}"] = None if row[k] is None or ref[k] is None else row[k] / ref[k] - 1.0
        row["delay_us"] = None if not row["edge_both"] else row["edge_us"] - ref["edge_us"]
        row["match_delay"] = bool(row["delay_us"] is not None and abs(row["delay_us"] - SAMPLE_US) < 1e-6)
        row["match_speed"] = bool(row["d_speed"] is not None and abs(row["d_speed"] - PAPER["speed_change"]) <= SPEED_TOL)
        row["match"] = row["match_delay"] and row["match_speed"]
    return row


def rows(results=ARCHIVE, variants=None):
    """The reference row, then the arcs pattern and every finished variant against it."""
    out, ref = [], None
    for name, d, case, _ in folders(results, variants or geo.variant_names()):
        res = load_results([case], d)[case]
        if res.get("status") != "ok":
            continue
        r = row_of(name, res, res["path_metrics"], ref)
        r["map"] = damage_map(d / case)
        if name == "reference":
            ref = r
        out.append(r)
    return out


def score(r):
    """Distance of a pattern from the paper's delay and speed change, in units of one sample and
    of the speed tolerance (inf where a crack misses the edge)."""
    if r.get("delay_us") is None or r.get("d_speed") is None:
        return math.inf
    return abs(r["delay_us"] - PAPER["edge_delay_us"]) / SAMPLE_US + abs(r["d_speed"] - PAPER["speed_change"]) / SPEED_TOL


def _f(v, nd=0, pct=False):
    if v is None:
        return "-"
    return f"{100 * v:+.1f} %" if pct else f"{v:.{nd}f}"


def _with(v, d, nd=0):
    return "-" if v is None else f"{v:.{nd}f} ({_f(d, pct=True)})"


def report_table(rs):
    """The variant table (markdown), the counts of matches, and the factor means."""
    ref = rs[0]
    head = ["pattern", "L [mm]", "reach [mm]", "cracks", "gap [mm]", "micro-cracks", "initiation [us]",
            "edge [us] (delay)", "init-edge speed [m/s] (change)", "window speed [m/s] (change)",
            "continuous path speed [m/s] (change)", "angle [deg]", "matches: delay, speed"]
    body = []
    for r in rs:
        edge = "-" if r["edge_us"] is None or not r["edge_both"] else (
            f"{r['edge_us']:.2f}" + ("" if r is ref else f" ({r['delay_us']:+.2f})"))
        m = "" if r is ref else ("yes" if r["match_delay"] else "no") + ", " + ("yes" if r["match_speed"] else "no")
        name = r["variant"] + (" (the deck's default)" if r["variant"] == DEFAULT else "")
        body.append([name, _f(r.get("L_mm")), _f(r.get("reach_mm")), r.get("direction", "-"), _f(r.get("gap_mm")),
                     "-" if r["cracks"] is None else int(r["cracks"]), _f(r["init_us"], 2), edge,
                     _with(r["speed"], r.get("d_speed")), _with(r["window"], r.get("d_window")),
                     _with(r["path"], r.get("d_path")), _f(r["angle"], 1), m])
    var = [r for r in rs if "L_mm" in r]
    lines = [f"Reference and {len(rs) - 1} patterns at 1 mm (both cracks: the mean of the two; edge '-': a crack "
             "that does not reach the edge by 117.45 us; micro-cracks: both tips). The paper: edge 95.7 against "
             "91.4 us (+4.3), init-edge speed 1188 against 1345 m/s (-11.7 %).", ""]
    lines += markdown(head, body)
    nd, ns, nb = (sum(r[k] for r in var) for k in ("match_delay", "match_speed", "match"))
    best = min(rs[1:], key=score, default=None)
    lines += ["", f"Of the {len(var)} variants, {nd} give the paper's delay (one sample), {ns} its speed change "
              f"(-12 % +- 5 points), {nb} both."]
    if best is not None:
        lines[-1] += (f" Closest to the paper (delay in samples plus speed change in units of 5 points): "
                      f"{best['variant']} (delay {_f(best.get('delay_us'), 2)} us, init-edge speed "
                      f"{_f(best.get('d_speed'), pct=True)}).")
    lines[-1] += (f" The deck's default crescent (`-var mc crescent`, kw.in's `variable crescent index`) is "
                  f"{DEFAULT}; arcs is the pattern about the tip (`-var crescent {ARCS}`).")
    # factor means: what moves the edge time and the speed
    lines += ["", "Factor means over the variants (delay over those whose two cracks reach the edge):", ""]
    fac = [("L [mm]", "L_mm"), ("reach [mm]", "reach_mm"), ("cracks", "direction"), ("gap [mm]", "gap_mm")]
    frows = []
    for label, k in fac:
        for lv in sorted({r[k] for r in var}, key=str):
            sel = [r for r in var if r[k] == lv]
            dl = [r["delay_us"] for r in sel if r["delay_us"] is not None]
            ds = [r["d_speed"] for r in sel if r["d_speed"] is not None]
            dp = [r["d_path"] for r in sel if r["d_path"] is not None]
            frows.append([label, _f(lv) if isinstance(lv, float) else lv, len(sel), f"{len(dl)}/{len(sel)}",
                          _f(float(np.mean(dl)) if dl else None, 2), _f(float(np.mean(ds)) if ds else None, pct=True),
                          _f(float(np.mean(dp)) if dp else None, pct=True)])
    lines += markdown(["factor", "level", "variants", "both cracks reach the edge", "mean delay [us]",
                       "mean init-edge speed change", "mean continuous path speed change"], frows)
    return "\n".join(lines) + "\n", best


def jittered_table(jit):
    """The closest variants at the perturbed impact speeds, each against the reference at the same
    speed: how often each match holds, and the range of the changes."""
    if not any(jit.values()):
        return ""
    head = ["pattern", "pairs", "delay matches", "delays [us]", "speed matches", "init-edge speed change",
            "continuous path speed change"]
    body = []
    for name, pairs in jit.items():
        if not pairs:
            continue
        rng = lambda k: ("-" if not [p[k] for p in pairs if p[k] is not None] else   # noqa: E731
                         f"{_f(min(p[k] for p in pairs if p[k] is not None), pct=True)} .. "
                         f"{_f(max(p[k] for p in pairs if p[k] is not None), pct=True)}")
        body.append([name, len(pairs), sum(p["match_delay"] for p in pairs),
                     ", ".join(_f(p["delay_us"], 2) for p in pairs), sum(p["match_speed"] for p in pairs),
                     rng("d_speed"), rng("d_path")])
    lines = ["", f"The {len(body)} closest variants again at {JITTERS} perturbed impact speeds (the micro-crack study's "
             "first references, 32 m/s within +-0.5 %), each against the reference at the same speed:", ""]
    return "\n".join(lines + markdown(head, body)) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--results", default=str(ARCHIVE), help="study folder (default: the repository's studies/crescent)")
    common.add_argument("--variants", help="comma-separated variants (default: all 36)")
    sub.add_parser("gen", help="write crescents/<variant>.in from the generator")
    p = sub.add_parser("path", help="write crescents/reference_path.txt from a finished reference run")
    p.add_argument("folder", help="the reference run's folder (result.json and its pathR.<step>.txt dumps)")
    p = sub.add_parser("run", parents=[common], help="run what is not finished (resumable)")
    p.add_argument("--np", dest="np_", type=int, default=2, help="MPI ranks per run (default 2)")
    p.add_argument("--accept-build", action="store_true", help="keep finished runs of another plugin build")
    p = sub.add_parser("check-build", parents=[common],
                       help="rerun reference and arcs with this plugin and deck; if they come out the same, record "
                            "its sources and the decks (every archived variant's inferred) in the study's builds.json "
                            "so that the study resumes with them")
    p.add_argument("--np", dest="np_", type=int, default=2, help="MPI ranks per run (default 2)")
    p = sub.add_parser("report", parents=[common], help="the variant table from the finished runs")
    p.add_argument("--page", help="also write the table into this page, between its crescent-variants markers")
    p.add_argument("--out", help="folder for the damage maps at 91.35 us (damage_91.4us.png)")
    a = ap.parse_args(argv)
    if a.cmd == "gen":
        write_includes()
        return 0
    if a.cmd == "path":
        print(write_path(a.folder))
        return 0
    variants = None
    if a.variants:
        variants = [v for v in a.variants.split(",") if v]
        try:
            [geo.parse(v) for v in variants]
        except ValueError as e:
            ap.error(f"--variants: {e}")
    if a.cmd == "check-build":
        try:
            return 0 if check(a.results, a.np_) else 1
        except RuntimeError as e:
            ap.error(str(e))
    if a.cmd == "run":
        try:
            run(a.results, variants, np_=a.np_, accept_build=a.accept_build)
            run_jittered(a.results, closest(rows(a.results, variants)), np_=a.np_, accept_build=a.accept_build)
        except RuntimeError as e:
            ap.error(str(e))
        return 0
    rs = rows(a.results, variants)
    if not rs or rs[0]["variant"] != "reference":
        ap.error(f"{a.results}: no finished reference run")
    text, best = report_table(rs)
    text += jittered_table(jittered_rows(a.results, closest(rs)))
    print(text)
    if a.page:
        replace_section(a.page, f"<!-- begin: {PAGE_BLOCK} (python3 -m pericrack study crescent report) -->",
                        f"<!-- end: {PAGE_BLOCK} -->", text)
    if a.out:
        out = pathlib.Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        shown = [rs[0]] + sorted((r for r in rs[1:] if r["map"] is not None), key=score)[:MAP_PANELS - 1]
        if rs[1]["variant"] == ARCS and rs[1] not in shown:
            shown[-1] = rs[1]
        label = lambda r: r["variant"] + (" (the default)" if r["variant"] == DEFAULT else "")   # noqa: E731
        panels = [(f"{label(r)}: edge {_f(r['edge_us'], 2)} us", r["map"]) for r in shown if r["map"] is not None]
        print(kw_figures.damage_maps(panels, out / "damage_91.4us.png"))
    return 0
