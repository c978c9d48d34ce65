"""The Kalthoff-Winkler cases of the paper (examples/kalthoff-winkler/kw.in): their names, deck
variables and parameters, the named sweeps, the crescent benchmark's micro-cracks, the paper's
labels and table of numbers. Pure Python: imports no LAMMPS, runs nothing.

  case_spec(name)      deck variables of reference, crescent, density_<m>_s<k>, area_<A>_s<k>
  canonical(name)      the folder a case runs in (area_A0_s<k> is density_1.00_s<k>)
  case_params(...)     what a finished result must match to be reused (case_deck: its deck hash)
  default_crescent()   the deck's default crescent pattern (kw.in's `variable crescent index`)
  sweep_cases(which)   the cases of a named sweep (SWEEPS)
  paper_label, series_groups   the paper's names and the panels of its Figs. 9 and 12"""
import csv
import hashlib
import math
import pathlib
import re

from .. import ROOT
from ..run import sweep

KWDIR = ROOT / "examples" / "kalthoff-winkler"
# names the command line takes for a case: `python3 -m pericrack run kw` is the reference case
CASE_ALIASES = {"kw": "reference"}
DECK = KWDIR / "kw.in"
PAPER_CSV = KWDIR / "paper_results.csv"
SAMPLE_US = 50 * 8.7e-8 * 1e6      # the paper's output interval, 4.35 us
MAP_SAMPLE = 21                    # 21 x 4.35 = 91.35 us: the paper's damage-map time
WINDOW = (52.2e-6, 91.4e-6)
# Rayleigh speed of the decks' steel (E 191 GPa, nu 1/4, rho 8000): compute crack/tip's value 18
RAYLEIGH_STEEL = 2842.0
DENSITIES = (0.75, 1.00, 1.25)
AREAS = ("A1", "A0", "A2")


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


def case_dir(results, name):
    return pathlib.Path(results) / canonical(name)


def case_groups(names):
    """{paper case: [its case names]}, in the order of names."""
    groups = {}
    for n in dict.fromkeys(names):
        groups.setdefault(group_of(n), []).append(canonical(n))
    return groups


SWEEPS = {"reference": "the reference case (no micro-cracks)",
          "crescent": "reference and the crescent benchmark (paper Sec. 3.1)",
          "densities": "reference and density_<m>_s<k>, m = 0.75, 1.00, 1.25 (paper Fig. 9)",
          "areas": "reference and area_<A>_s<k>, A = A1, A0, A2 (paper Fig. 12; area_A0 = density_1.00)",
          "all": "reference, crescent, the densities and the areas (27 cases with 5 seeds)"}
CASE_NAMES = ("reference (kw), crescent, density_<m>_s<k> (micro-crack density m x n0: the paper's 0.75, 1.00, "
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


def default_crescent(deck=DECK):
    """The deck's default crescent pattern: NAME of its line `variable crescent index NAME` (the
    include crescents/NAME.in), read from kw.in so the name lives in one place."""
    m = re.search(r"^variable\s+crescent\s+index\s+(\S+)", pathlib.Path(deck).read_text(), re.M)
    if m is None:
        raise RuntimeError(f"{deck}: no line `variable crescent index NAME` (the default crescent)")
    return m.group(1)


def deck_hash(crescent=None, model="pmb"):
    """The deck's files (kw.in, its includes beside it, the potential of the model: pmb
    potentials/maraging_steel.in, lps potentials/maraging_steel_lps.in) and, for a crescent
    pattern (deck variable crescent NAME), its include crescents/NAME.in."""
    h = hashlib.sha256()
    potential = {"pmb": "maraging_steel.in", "lps": "maraging_steel_lps.in"}[model]
    files = sorted(KWDIR.glob("*.in")) + [ROOT / "potentials" / potential]
    if crescent is not None:
        files.append(KWDIR / "crescents" / f"{crescent}.in")
    for p in files:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def case_deck(name, deck_vars=None):
    """The deck hash of a case: the potential of its deck variable model (default pmb); with
    micro-cracks crescent its pattern's include is part of it, the deck variable crescent's or,
    without one, the deck's default (default_crescent()); the other cases do not read a pattern
    (a deck variable crescent changes nothing there)."""
    dv = deck_vars or {}
    model = str(dv.get("model", "pmb"))
    if case_spec(canonical(name))["mc"] != "crescent":
        return deck_hash(model=model)
    return deck_hash(dv.get("crescent") or default_crescent(), model)


def case_params(name, dx, nsample=27, s0_rule="energy", pair="peri/pmb", deck_vars=None, deck=None):
    """What a finished result must match to be reused. deck_vars: further deck variables
    (dtfrac, dtlimit, vimp, mimp, contact, horizon_ratio, crescent; see kw.in), stored only when
    given; deck: the deck hash to record (default case_deck(); a study passes an earlier hash its
    builds.json shows to give the same results)."""
    s = case_spec(canonical(name))
    extra = {"vars": {k: str(v) for k, v in sorted(deck_vars.items())}} if deck_vars else {}
    return {**extra, "case": canonical(name), "dx": float(dx), "nsample": int(nsample), "s0_rule": s0_rule, "pair": pair,
            "mc": s["mc"], "area": s["area"], "mult": s["mult"], "seed": s["seed"],
            "deck": deck or case_deck(name, deck_vars)}


def crescent_segments(theta_c=-20.0):
    """The arcs pattern (crescents/arcs.in, `-var crescent arcs`): tangential 3 mm micro-cracks
    on three arcs (8, 16, 24 mm) about the right notch tip,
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


def crescent_include(segs=None, header=None):
    """The include of a crescent pattern: one fix peri/precut (ID mc) with a segment per crack
    about the right tip (segs: (x1, y1, x2, y2) offsets [m]) and its mirror image at the left;
    default: the arcs pattern (crescent_segments) and its header."""
    lines = list(header or ["# Crescent pattern arcs (paper Sec. 3.1): generated by `python3 -m pericrack gen-crescent`.",
                            "# Tangential 3 mm through-thickness micro-cracks on arcs of radius 8, 16, 24 mm about each",
                            "# notch tip, spanning +-30/40 deg about the expected crack direction (70 deg from the notch",
                            "# axis, outward). Left notch = mirror image. Offsets are from the tip (v_xnotch, v_ytip)."])
    lines.append("fix             mc all peri/precut units box every ${ne} write ${out}/microcracks.txt &")
    segs = crescent_segments() if segs is None else segs
    body = []
    for side in (1, -1):
        for x1, y1, x2, y2 in segs:
            xs = "v_xnotch" if side > 0 else "-v_xnotch"
            body.append(f"                segment $({xs}{side * x1:+.6e}) $(v_ytip{y1:+.6e}) "
                        f"$({xs}{side * x2:+.6e}) $(v_ytip{y2:+.6e}) ${{zlo}} ${{zhi}}")
    lines += [b + " &" for b in body[:-1]] + [body[-1]]
    return "\n".join(lines) + "\n"


def load_paper(path=PAPER_CSV):
    rows = {}
    with open(path) as fh:
        for r in csv.DictReader(l for l in fh if not l.startswith("#")):
            rows[r["case"]] = r
    return rows


def titled(label, case):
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
