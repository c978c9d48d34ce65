#!/usr/bin/python3
"""Bad inputs for every pericrack style, and what LAMMPS makes of each.

Runs a list of inputs (missing and invalid values, unknown and repeated keywords, out-of-range and
non-finite numbers, missing regions and files, wrong atom or pair style, ...) for fix peri/precut,
fix peri/impactor, compute crack/tip, fix peri/timestep, fix peri/energy and pair_style peri/pmb/fast
(and unusual inputs whose results are checked against a twin deck: other unit styles, vectors of
extreme scale; and runs that skip what the styles rely on: respa, renumbered atoms), each in a
fresh LAMMPS instance (LAMMPS' Python module, built with exceptions), and records the outcome:

  ERROR     LAMMPS stopped with an error (its message's first line is kept)
  WARNING   it ran, printing a warning (the text is kept)
  ACCEPTED  it ran without a word
  RIGHT     (checked cases) it ran, and its result is its twin deck's (or the analytic value)
  WRONG     (checked cases) it ran, and its result is not: a silent wrong result -- never acceptable
  CRASH     the process died (signal or exit)          -- never acceptable
  HANG      no answer within the per-case time limit   -- never acceptable

Each case says what it must give: `error` (an ERROR, whose message contains the case's words when
it names them), `report` (an ERROR or a WARNING: never silent), `accept` (controls: valid inputs,
so that a check that refuses everything is noticed) or `right` (an unusual but valid input whose
result must be that of its twin: the same body in si units, an axis of ordinary size).

  /usr/bin/python3 tests/python/bad_inputs.py                          # table on stdout, exit 1 on a problem
  /usr/bin/python3 tests/python/bad_inputs.py --write docs/reliability.md
  /usr/bin/python3 tests/python/bad_inputs.py -k impactor              # only cases whose name has this

The host's env.sh must be sourced (lmp's Python module on PYTHONPATH); the plugin is
build/pericrackplugin.so or --plugin / $PERICRACK_PLUGIN. tests/python/test_bad_inputs.py runs it.
"""
import argparse
import collections
import json
import math
import os
import pathlib
import re
import select
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_PLUGIN = os.environ.get("PERICRACK_PLUGIN", str(ROOT / "build" / "pericrackplugin.so"))
COMMAND = "/usr/bin/python3 tests/python/bad_inputs.py --write docs/reliability.md"

DX = 0.002                                   # lattice spacing of the test body (m)
DELTA = 3.015 * DX                           # horizon
C_PMB = 12.0 * 191.0e9 / (math.pi * DELTA ** 4)    # micromodulus of steel at nu = 1/4

# must "right": an accepted input whose result is checked; probe: an equal-style expression read
# after the run, compared with the same expression of the twin deck times factor (relative 1e-6)
Case = collections.namedtuple("Case", "style name shown script must words probe twin factor",
                              defaults=(None, None, 1.0))


# ---- decks -------------------------------------------------------------------------------------

def body(pair="peri/pmb", atom_style="peri", n=(6, 6, 4), coeff=None, volume=True, nve=True):
    """A small steel block on a simple cubic lattice (SI units), the plugin loaded first."""
    nx, ny, nz = n
    lines = ["plugin load {plugin}", "units si", "boundary s s s", f"atom_style {atom_style}"]
    if atom_style == "peri":
        lines.append("atom_modify map array")
    lines += [f"lattice sc {DX}",
              f"region box block -0.5 {nx - 0.5} -0.5 {ny - 0.5} -0.5 {nz - 0.5} units lattice",
              "create_box 1 box", "create_atoms 1 box"]
    if atom_style == "peri":
        lines.append("set group all density 8000")
        if volume:
            lines.append(f"set group all volume {DX ** 3}")
    else:
        lines.append("mass 1 8.0e-5")
    if pair:
        lines += [f"pair_style {pair}", coeff or f"pair_coeff * * {C_PMB:.10e} {DELTA:.10e} 0.01 0.0"]
    lines.append("neighbor 0.0001 bin")
    if nve:
        lines.append("fix nve all nve")
    lines.append("timestep 1e-8")
    return "\n".join(lines) + "\n"


# ---- the cases ---------------------------------------------------------------------------------

def adder(out, style, command, between="", lattice=False):
    """add(name, args, ...): a case running `command args` (command names {group}) after `pre` on
    `deck` (default: body()), then `between` and `post`. lattice: the style takes `units`; the
    controls and the cases that must report, where args leave that keyword out, get an explicit
    `units lattice` (their numbers are lattice spacings: without it the style warns that an SI deck
    left units out, which would hide a silent acceptance); explicit=False keeps args as they are."""
    def add(name, args, must="error", words=None, pre="", deck=None, post="run 0", group="all",
            explicit=True):
        if lattice and explicit and must != "error" and not re.search(r"\bunits\b", args):
            args = f"{args} units lattice"
        cmd = f"{command.format(group=group)} {args}".rstrip()
        script = (deck if deck is not None else body()) + pre + "\n" + cmd + "\n" + between + post + "\n"
        out.append(Case(style, name, (pre + "\n" if pre else "") + cmd, script, must, words))
    return add


def atomic():
    """The block in atom_style atomic (no rmass, no vfrac), with a plain pair style."""
    return body(pair="lj/cut 0.01", atom_style="atomic", coeff="pair_coeff * * 1.0 0.001")


NOBODY = body() + "group nobody id 99999\n"    # an empty group

def precut_cases():
    out = []
    add = adder(out, "fix peri/precut", "fix cut {group} peri/precut", lattice=True)

    seg = "segment 1 1 4 4 -1 4"
    rnd = "random count 5 region r length 1 z -1 4 seed 3"
    reg = "region r block 0 5 0 5 INF INF units lattice"
    add("control: one segment", seg, "accept")
    add("control: plane, segment and a random population", f"plane 2.5 2.5 1.5 1 0 0 0 1 0 4 4 {seg} {rnd}",
        "accept", pre=reg)
    add("control: crack keywords repeat", f"{seg} segment 2 1 2 4 -1 4 write cracks.txt write again.txt", "accept")
    add("no crack at all", "", words="no crack")
    add("settings only, no crack", "damage ignore every 2", words="defines no crack")
    add("unknown keyword", f"{seg} notch 3", words="'notch'")
    add("plane: 3 of 11 values", "plane 1 2 3", words="plane: needs 11")
    add("plane: a word for a number", "plane 1 2 3 0 0 1 1 0 0 x 1", words="'x'")
    add("plane: zero length", "plane 1 2 3 0 0 1 1 0 0 0 1", words="lengths must be positive")
    add("plane: negative length", "plane 1 2 3 0 0 1 1 0 0 -2 1", words="lengths must be positive")
    add("plane: zero normal", "plane 1 2 3 0 0 0 1 0 0 1 1", words="zero vector")
    add("plane: in-plane axis along the normal", "plane 1 2 3 0 0 1 0 0 2 1 1")
    add("plane: axis not perpendicular", "plane 1 2 3 0 0 1 1 0 1 1 1", words="not perpendicular")
    add("plane: nan", "plane nan 2 3 0 0 1 1 0 0 1 1", words="nan")
    add("plane: inf", "plane 1 2 3 0 0 1 1 0 0 inf 1", words="inf")
    add("plane: overflowing 1e400", "plane 1 2 3 0 0 1 1 0 0 1e400 1")
    add("segment: 5 of 6 values", "segment 1 1 4 4 -1")
    add("segment: zero length", "segment 1 1 1 1 0 2", words="zero length")
    add("segment: zhi below zlo", "segment 1 1 2 2 3 2", words="zhi must be larger")
    add("segment: zhi equal to zlo", "segment 1 1 2 2 2 2", words="zhi must be larger")
    add("segment: overflowing 1e400", "segment 1 1 1e400 4 -1 4")
    add("segment: outside the body", "segment 100 100 104 104 -1 4", "report", words="outside the body")
    add("segment: inside the body between two rows, cuts no bond", "segment 1.2 1.2 1.3 1.3 -1 4", "report")
    add("file: missing", "file does-not-exist.txt", words="cannot open crack file does-not-exist.txt")
    add("file: malformed line", "file bad.txt", words="bad.txt",
        pre='print "segment 0 0 1 one 0 1" file bad.txt screen no')
    add("file: no crack in it", "file empty.txt", words="defines no crack",
        pre='print "# nothing" file empty.txt screen no')
    add("file: no crack, beside a segment", f"file empty.txt {seg}", "report", words="defines no crack",
        pre='print "# nothing" file empty.txt screen no')
    add("file: name missing", "file")
    add("write: unwritable path", f"{seg} write /nonexistent-dir/cracks.txt", words="cannot write")
    add("damage: invalid", f"damage maybe {seg}", words="count or ignore")
    add("damage: given twice", f"damage count {seg} damage ignore", words="damage: given twice")
    add("units: invalid", f"units meters {seg}", words="units must be box or lattice")
    add("units: given twice", f"units lattice {seg} units box", words="units: given twice")
    add("units lattice with lattice none", seg, words="needs a lattice command", pre="lattice none 1.0")
    add("units left out in an SI deck (lattice by default)", seg, "report", words="write units box", explicit=False)
    add("every: zero", f"{seg} every 0", words="every")
    add("every: negative", f"{seg} every -3", words="every")
    add("every: not an integer", f"{seg} every 1.5")
    add("every: given twice", f"every 5 {seg} every 1", words="every: given twice")
    add("random: neither count nor density", "random 5 region r length 1 z -1 4 seed 3", pre=reg)
    add("random: count 0", "random count 0 region r length 1 z -1 4 seed 3", words="count", pre=reg)
    add("random: negative count", "random count -4 region r length 1 z -1 4 seed 3", words="count", pre=reg)
    add("random: count 1e8", "random count 100000000 region r length 1 z -1 4 seed 3",
        words="count 100000000", pre=reg)
    add("random: count 1.5", "random count 1.5 region r length 1 z -1 4 seed 3", pre=reg)
    add("random: density 0", "random density 0 region r length 1 z -1 4 seed 3", words="density", pre=reg)
    add("random: density 1e9", "random density 1e9 region r length 1 z -1 4 seed 3", words="is above the most micro-cracks", pre=reg)
    add("random: density 1e300", "random density 1e300 region r length 1 z -1 4 seed 3", words="is above the most micro-cracks",
        pre=reg)
    add("random: density too low for one crack", "random density 1e-6 region r length 1 z -1 4 seed 3",
        "report", words="defines no crack", pre=reg)
    add("random: no region", "random count 5 length 1 z -1 4 seed 3", words="needs a region")
    add("random: nonexistent region", "random count 5 region nowhere length 1 z -1 4 seed 3",
        words="region nowhere does not exist")
    add("random: region without a bounding box", "random count 5 region r length 1 z -1 4 seed 3",
        words="no bounding box", pre="region r plane 0 0 0 1 0 0")
    add("random: no length", "random count 5 region r z -1 4 seed 3", words="needs length", pre=reg)
    add("random: zero length", "random count 5 region r length 0 z -1 4 seed 3", words="length", pre=reg)
    add("random: Lmax below L", "random count 5 region r length 2 1 z -1 4 seed 3", words="length", pre=reg)
    add("random: infinite length", "random count 5 region r length 1e400 z -1 4 seed 3", words="random length: value 1e400 is not finite",
        pre=reg)
    add("random: no z", "random count 5 region r length 1 seed 3", words="needs length, z", pre=reg)
    add("random: z reversed", "random count 5 region r length 1 z 4 -1 seed 3", words="zlo < zhi", pre=reg)
    add("random: z overflowing", "random count 5 region r length 1 z -1 1e400 seed 3", words="random z: value 1e400 is not finite",
        pre=reg)
    add("random: no seed", "random count 5 region r length 1 z -1 4", words="seed", pre=reg)
    add("random: seed 0", "random count 5 region r length 1 z -1 4 seed 0", words="seed", pre=reg)
    add("random: seed not an integer", "random count 5 region r length 1 z -1 4 seed 2.5", pre=reg)
    add("random: angle reversed", f"{rnd} angle 90 10", words="amin <= amax", pre=reg)
    add("random: angle nan", f"{rnd} angle nan 10", words="nan", pre=reg)
    add("random: angle overflowing", f"{rnd} angle 0 1e400", words="random angle: value 1e400 is not finite", pre=reg)
    add("random: negative spacing", f"{rnd} spacing -1", words="spacing", pre=reg)
    add("random: spacing too large to fit the count", "random count 50 region r length 1 z -1 4 seed 3 spacing 3",
        words="cannot fit", pre=reg)
    add("random: attempts 0", f"{rnd} attempts 0", words="attempts", pre=reg)
    add("random: attempts 2e9", f"{rnd} attempts 2000000000", words="attempts 2000000000", pre=reg)
    add("random: attempts too few to place anything", "random count 50 region r length 1 z -1 4 seed 3 attempts 20",
        words="attempts 20", pre=reg)
    add("random: nonexistent exclude region", f"{rnd} exclude nowhere", words="region nowhere does not exist",
        pre=reg)
    add("random: crossing maybe", f"{rnd} crossing maybe", words="yes or no", pre=reg)
    add("random: unknown keyword", f"{rnd} wiggle 2", words="'wiggle'", pre=reg)
    add("random: region far from the body", "random count 5 region far length 1 z -1 4 seed 3", "report",
        pre="region far block 100 110 100 110 INF INF units lattice")
    add("random: z range beside the body", "random count 5 region r length 1 z 50 60 seed 3", "report", pre=reg)
    add("random: crowded, long cracks far beyond what fits",
        "random count 1000000 region r length 6 z -1 4 seed 3", words="gave up after", pre=reg)
    add("atom style atomic", seg, deck=atomic(), words="requires atom_style peri")
    add("no pair style", seg, deck=body(pair=None), words="requires a peri pair style")
    lps = body(pair="peri/lps", coeff=f"pair_coeff * * 1.4e11 7.6e10 {DELTA} 0.01 0.0")
    add("control: pair style peri/lps", seg, "accept", deck=lps)
    add("control: peri/lps, wvolume all", f"{seg} wvolume all", "accept", deck=lps)
    add("wvolume: invalid", f"{seg} wvolume some", words="wvolume", deck=lps)
    add("wvolume: given twice", f"{seg} wvolume all wvolume intact", words="wvolume: given twice", deck=lps)
    add("wvolume: two fixes, two conventions", f"{seg} wvolume all", words="one convention", deck=lps,
        pre="fix first all peri/precut segment 1 2 4 2 -1 4 units lattice")
    return out


IMPACTOR = ("cylinder axis x center -0.012 0.005 0.003 radius 0.004 length 0.02 mass 1 velocity 10 0 0 "
            "units box")


def impactor_cases():
    out = []
    add = adder(out, "fix peri/impactor", "fix imp {group} peri/impactor", lattice=True)

    g = IMPACTOR
    add("control: kinematic contact", g, "accept", post="run 10")
    add("control: penalty contact", g + " contact penalty 1e17", "accept", post="run 10")
    add("no geometry", "", words="geometry keyword missing")
    add("geometry sphere", g.replace("cylinder", "sphere"), words="'sphere'")
    for kw, cut in (("axis", " axis x"), ("center", " center -0.012 0.005 0.003"), ("radius", " radius 0.004"),
                    ("length", " length 0.02"), ("mass", " mass 1"), ("velocity", " velocity 10 0 0")):
        add(f"{kw} missing", g.replace(cut, ""), words=kw)
    add("axis w", g.replace("axis x", "axis w"), words="'w'")
    add("axis without value", "cylinder axis")
    add("center with 2 values", g.replace("center -0.012 0.005 0.003", "center -0.012 0.005"))
    add("center nan", g.replace("center -0.012", "center nan"), words="nan")
    add("center overflowing 1e400", g.replace("center -0.012", "center 1e400"))
    add("radius 0", g.replace("radius 0.004", "radius 0"), words="radius must be positive")
    add("radius negative", g.replace("radius 0.004", "radius -1"), words="radius must be positive")
    add("radius overflowing 1e400", g.replace("radius 0.004", "radius 1e400"))
    add("length 0", g.replace("length 0.02", "length 0"), words="length must be positive")
    add("length overflowing 1e400", g.replace("length 0.02", "length 1e400"))
    add("mass 0", g.replace("mass 1", "mass 0"), words="mass must be positive")
    add("mass negative", g.replace("mass 1", "mass -2"), words="mass must be positive")
    add("mass nan", g.replace("mass 1", "mass nan"), words="nan")
    add("mass inf", g.replace("mass 1", "mass inf"), words="inf")
    add("mass overflowing 1e400", g.replace("mass 1", "mass 1e400"))
    add("mass a word", g.replace("mass 1", "mass heavy"), words="heavy")
    add("velocity with 2 values", g.replace("velocity 10 0 0", "velocity 10 0"))
    add("velocity inf", g.replace("velocity 10 0 0", "velocity 10 inf 0"), words="inf")
    add("velocity overflowing 1e400", g.replace("velocity 10 0 0", "velocity 1e400 0 0"))
    add("contact glue", g + " contact glue", words="'glue'")
    add("contact penalty without K", g + " contact penalty", words="contact: needs 2 value")
    add("contact penalty 0", g + " contact penalty 0", words="penalty K must be positive")
    add("contact penalty negative", g + " contact penalty -1", words="penalty K must be positive")
    add("contact penalty overflowing 1e400", g + " contact penalty 1e400")
    add("contact penalty too stiff for dt", g + " contact penalty 1e22", words="too large for contact penalty")
    add("units meters", g.replace("units box", "units meters"), words="units must be box or lattice")
    add("units lattice with lattice none", g.replace(" units box", ""), words="needs a lattice command",
        pre="lattice none 1.0")
    add("units left out in an SI deck (lattice by default)",
        "cylinder axis x center -12 2.5 1.5 radius 2 length 10 mass 1 velocity 10 0 0", "report",
        words="write units box", explicit=False)
    add("unknown keyword", g + " spin 3", words="'spin'")
    add("axis given twice", g.replace("axis x", "axis x axis y"), words="axis: given twice")
    add("contact given twice", g + " contact kinematic contact penalty 1e16", words="contact: given twice")
    add("velocity given twice", g + " velocity 0 0 0", words="velocity: given twice")
    add("units given twice", g + " units lattice", words="units: given twice")
    add("1.5 spacings per step (tunnels)", g.replace("velocity 10 0 0", "velocity 30000 0 0"), words="tunnels",
        pre="timestep 1e-7")
    add("0.25 spacings per step", g.replace("velocity 10 0 0", "velocity 5000 0 0"), "report",
        words="particle spacings per step", pre="timestep 1e-7")
    add("dt raised by fix peri/timestep to 1 spacing per step", g.replace("velocity 10 0 0", "velocity 8000 0 0"),
        words="tunnels", pre="fix dtc all peri/timestep set 0.9")
    add("starts overlapping the body", g.replace("center -0.012", "center -0.008"), "report",
        words="overlapping")
    add("empty group", g, words="has no atoms", deck=NOBODY, group="nobody")
    add("run_style respa", g, words="respa", pre="run_style respa 2 2")
    add("atom style atomic", g, deck=atomic(), words="rmass and vfrac")
    return out


def tip_cases():
    out = []
    add = adder(out, "compute crack/tip", "compute tip {group} crack/tip", between="thermo_style custom step c_tip[1]\n",
                 lattice=True)

    s = "seed 1 2 1"
    add("control: seed and every keyword", f"{s} threshold 0.2 damage total link 1.5 capture 2 region r "
        "direction 1 0 0 initiation 3 edge 1 faces xy", "accept", pre="region r block INF INF INF INF INF INF")
    add("no seed", "threshold 0.3", words="missing seed")
    add("nothing", "", words="missing seed")
    add("seed not first", f"threshold 0.3 {s}", words="missing seed")
    add("seed with 2 values", "seed 1 2", words="seed needs 3 values")
    add("seed a word", "seed 1 x 2", words="'x'")
    add("seed nan", "seed 1 nan 2", words="seed")
    add("seed overflowing 1e400", "seed 1 1e400 2", words="not finite")
    add("seed outside the body", "seed 100 100 100", "report", words="seed")
    add("seed given twice", f"{s} seed 2 2 1", words="seed: given twice")
    add("threshold a word", f"{s} threshold abc", words="'abc'")
    add("threshold 1.5", f"{s} threshold 1.5", words="threshold must be in [0,1)")
    add("threshold 1", f"{s} threshold 1", words="threshold must be in [0,1)")
    add("threshold negative", f"{s} threshold -0.1", words="threshold must be in [0,1)")
    add("threshold without value", f"{s} threshold", words="threshold")
    add("threshold given twice", f"{s} threshold 0.2 threshold 0.4", words="threshold: given twice")
    add("damage invalid", f"{s} damage some", words="run, total or joined")
    add("link 0", f"{s} link 0", words="link must be positive")
    add("link negative", f"{s} link -1", words="link must be positive")
    add("capture 0", f"{s} capture 0", words="capture must be positive")
    add("initiation negative", f"{s} initiation -1", words="initiation must be non-negative")
    add("edge negative", f"{s} edge -1", words="edge must be non-negative")
    add("edge inf", f"{s} edge inf", words="edge")
    add("region nonexistent", f"{s} region nowhere", words="region nowhere does not exist")
    add("direction zero", f"{s} direction 0 0 0", words="non-zero vector")
    add("direction with 2 values", f"{s} direction 1 0", words="direction")
    add("faces xq", f"{s} faces xq", words="faces must be a combination")
    add("faces given twice", f"{s} faces x link 2 faces y", words="faces: given twice")
    add("units cm", f"{s} units cm", words="units must be box or lattice")
    add("units given twice", f"{s} units box units lattice", words="units: given twice")
    add("units lattice with lattice none", s, words="needs a lattice command", pre="lattice none 1.0")
    add("units left out in an SI deck (lattice by default)", s, "report", words="write units box", explicit=False)
    add("control: the crack-path keywords", f"{s} thickness z through 0.6 resample 3 branch 6 jump 0.8 "
        "rayleigh 2800", "accept")
    add("thickness w", f"{s} thickness w", words="thickness must be x, y, z or none")
    add("through 0", f"{s} through 0", words="through must be in (0,1]")
    add("through above 1", f"{s} through 1.2", words="through must be in (0,1]")
    add("resample 0", f"{s} resample 0", words="resample must be positive")
    add("branch negative", f"{s} branch -2", words="branch must be positive")
    add("jump 0", f"{s} jump 0", words="jump must be positive")
    add("jump nan", f"{s} jump nan", words="jump")
    add("rayleigh negative", f"{s} rayleigh -1", words="rayleigh must be a positive speed")
    add("thickness given twice", f"{s} thickness z thickness x", words="thickness: given twice")
    add("control: notch", f"{s} notch 1 5 1 thickness z", "accept")
    add("notch with 2 values", f"{s} notch 1 5", words="notch: needs 3 value(s)")
    add("notch a word", f"{s} notch 1 y 1", words="'y'")
    add("notch inf", f"{s} notch 1 inf 1", words="notch")
    add("notch end at the seed", f"{s} notch 1 2 1", words="notch: its end must differ from the seed point")
    add("notch along the thickness only", f"{s} notch 1 2 3 thickness z", words="along the thickness axis only")
    add("notch given twice", f"{s} notch 1 5 1 notch 1 6 1", words="notch: given twice")
    add("unknown keyword", f"{s} bogus 3", words="'bogus'")
    add("empty group", s, words="empty", deck=NOBODY, group="nobody")
    add("no peri pair style", s, deck=body(pair="zero 0.01", coeff="pair_coeff * *"), words="PERI_NEIGH")
    add("atom style atomic", s, deck=atomic(), words="requires atom_style peri")
    return out


def timestep_cases():
    out = []
    add = adder(out, "fix peri/timestep", "fix dtc {group} peri/timestep")

    add("control: no keyword", "", "accept")
    add("control: every keyword", "set 0.5 limit 0.9 action warn finite 5 speed 1000", "accept", post="run 10")
    add("set -1", "set -1", words="set must be a positive fraction")
    add("set 0", "set 0", words="set must be a positive fraction")
    add("set nan", "set nan", words="nan")
    add("set overflowing 1e400", "set 1e400", words="set")
    add("set above the limit", "set 1.5", words="above its own limit")
    add("set without value", "set", words="needs a value")
    add("set a word", "set half", words="half")
    add("limit 0", "limit 0", words="limit must be positive")
    add("limit negative", "limit -2", words="limit must be positive")
    add("limit overflowing 1e400", "limit 1e400", words="limit must be positive")
    add("action stop", "action stop", words="action must be error or warn")
    add("finite negative", "finite -2", words="finite must be >= 0")
    add("finite not an integer", "finite 1.5")
    add("speed 0", "speed 0", words="speed must be positive")
    add("speed inf", "speed inf", words="inf")
    add("speed with finite 0 (never checked)", "finite 0 speed 100", words="speed")
    add("unknown keyword", "every 3", words="'every'")
    add("set given twice", "set 0.5 set 0.4", words="set: given twice")
    add("limit given twice", "limit 2 action warn limit 3", words="limit: given twice")
    add("finite given twice", "finite 1 finite 10", words="finite: given twice")
    add("typed step above the limit", "", words="above limit", pre="timestep 1e-6")
    add("typed step above the limit, action warn", "action warn", "report", words="above limit",
        pre="timestep 1e-6")
    add("typed step above the bound, below a raised limit", "limit 1e6", "report", words="may go unstable",
        pre="timestep 1e-6")
    add("lattice none 1.0", "", words="requires a lattice command giving the particle spacing",
        pre="lattice none 1.0")
    add("group without bonds", "", words="no intact bond",
        deck=body(coeff=f"pair_coeff * * {C_PMB:.10e} {0.5 * DX} 0.01 0.0"))
    add("no pair style", "", deck=body(pair=None), words="requires pair_style peri/pmb")
    add("control: pair style peri/lps", "", "accept",
        deck=body(pair="peri/lps", coeff=f"pair_coeff * * 1.4e11 7.6e10 {DELTA} 0.01 0.0"))
    add("pair style peri/ves", "", words="not of peri/ves",
        deck=body(pair="peri/ves", coeff=f"pair_coeff * * 1.4e11 7.6e10 {DELTA} 0.01 0.0 0.5 1e-6"))
    add("atom style atomic", "", deck=atomic(), words="requires atom style peri")
    return out


def pair_cases():
    out = []
    good = f"pair_coeff * * {C_PMB:.10e} {DELTA:.10e} 0.01 0.0"

    def add(name, coeff=good, must="error", words=None, style="peri/pmb/fast", pre="", deck=None, post="run 0"):
        d = deck if deck is not None else body(pair=style, coeff=coeff)
        shown = (pre + "\n" if pre else "") + f"pair_style {style}\n{coeff}"
        out.append(Case("pair_style peri/pmb/fast", name, shown, d + pre + "\n" + post + "\n", must, words))

    add("control: as peri/pmb", must="accept", post="velocity all create 1.0 1 loop geom\nrun 10")
    add("a value where a keyword belongs", style="peri/pmb/fast 1.0", words="unknown keyword 1.0")
    add("keyword without its value", style="peri/pmb/fast precision", words="precision: needs 1 value(s)")
    add("precision half", style="peri/pmb/fast precision half", words="precision: must be double, mixed or single")
    add("path fastest", style="peri/pmb/fast path fastest", words="path: must be auto, grid, cache or generic")
    add("precision mixed on the bond cache", style="peri/pmb/fast path cache precision mixed",
        words="precision mixed needs the lattice-grid path")
    add("precision single on the general path", style="peri/pmb/fast path generic precision single",
        words="precision single needs the lattice-grid path")
    add("a keyword twice", style="peri/pmb/fast path grid path cache", words="path")
    add("block not a multiple of 16", style="peri/pmb/fast block 100", words="block: must be a positive multiple of 16")
    add("classes above 64", style="peri/pmb/fast classes 65", words="classes: must be 0 to 64")
    add("pair_coeff with 3 values", coeff="pair_coeff * * 1.0 0.006 0.01", words="Incorrect args")
    add("pair_coeff with 5 values", coeff=good + " 7", words="Incorrect args")
    add("no pair_coeff", coeff="# (none)", words="All pair coeffs are not set")
    add("pair_coeff type 2 of 1", coeff=good.replace("* *", "2 2"), words="Numeric index 2 is out of bounds")
    add("micromodulus 0", coeff=good.replace(f"{C_PMB:.10e}", "0"), words="micromodulus")
    add("micromodulus negative", coeff=good.replace(f"{C_PMB:.10e}", f"-{C_PMB:.10e}"), words="micromodulus")
    add("micromodulus overflowing 1e400", coeff=good.replace(f"{C_PMB:.10e}", "1e400"), words="micromodulus")
    add("micromodulus nan", coeff=good.replace(f"{C_PMB:.10e}", "nan"), words="nan")
    add("horizon 0", coeff=good.replace(f"{DELTA:.10e}", "0"), words="horizon")
    add("horizon negative", coeff=good.replace(f"{DELTA:.10e}", "-0.006"), words="horizon")
    add("horizon below the spacing (no bonds)", coeff=good.replace(f"{DELTA:.10e}", f"{0.5 * DX}"), must="report",
        words="no bond")
    add("critical stretch 0", coeff=good.replace(" 0.01 ", " 0 "), words="critical stretch")
    add("critical stretch negative", coeff=good.replace(" 0.01 ", " -0.01 "), words="critical stretch")
    add("alpha overflowing 1e400", coeff=good.rsplit(" ", 1)[0] + " 1e400", words="alpha")
    add("lattice none 1.0", pre="lattice none 1.0", words="requires a lattice command giving the particle spacing")
    add("lattice not cubic", pre="lattice custom 0.002 a1 1 0 0 a2 0 1.5 0 a3 0 0 1 basis 0 0 0",
        words="lattice identical in x, y, and z")
    add("particle volumes left at 1 (no set volume)", deck=body(pair="peri/pmb/fast", volume=False), must="report",
        words="volume")
    add("no atom map", deck=body(pair="peri/pmb/fast").replace("atom_modify map array\n", ""),
        words="requires an atom map")
    add("atom style atomic", deck=body(pair="peri/pmb/fast", atom_style="atomic", coeff=good),
        words="requires atom style peri")
    return out


# per SI unit of the unit styles the twins use: length, time, mass, energy (physical constants)
KG_PER_GMOL = 1.66053906660e-27
UNIT_FACTORS = {"si": (1.0, 1.0, 1.0, 1.0),
                "metal": (1e10, 1e12, 1.0 / KG_PER_GMOL, 1.0 / 1.602176634e-19),
                "real": (1e10, 1e15, 1.0 / KG_PER_GMOL, 6.02214076e23 / 4184.0)}


def units_body(style):
    """body() written in another LAMMPS unit style, with a velocity ramp that stretches the bonds."""
    L, T, M, En = UNIT_FACTORS[style]
    dx = DX * L
    c = C_PMB * En / L ** 7
    v = 5.0 * L / T
    return (f"plugin load {{plugin}}\nunits {style}\nboundary s s s\natom_style peri\natom_modify map array\n"
            f"lattice sc {dx!r}\nregion box block -0.5 5.5 -0.5 5.5 -0.5 3.5 units lattice\n"
            f"create_box 1 box\ncreate_atoms 1 box\nset group all density {8000.0 * M / L ** 3!r}\n"
            f"set group all volume {dx ** 3!r}\npair_style peri/pmb\n"
            f"pair_coeff * * {c!r} {3.015 * dx!r} 0.01 0.0\nneighbor {0.05 * dx!r} bin\nfix nve all nve\n"
            f"velocity all ramp vx {-v!r} {v!r} x 0.0 {5 * dx!r} units box\ntimestep {1e-8 * T!r}\n")


def energy_cases():
    out = []
    add = adder(out, "fix peri/energy", "fix en {group} peri/energy")
    imp = "fix imp all peri/impactor cylinder axis x center -0.012 0.005 0.003 radius 0.004 length 0.02 " \
          "mass 1 velocity 10 0 0 units box"
    add("control: no keyword", "", "accept", post="run 10")
    add("control: every keyword", "every 2 peratom 4 impactor imp", "accept", pre=imp, post="run 10")
    add("every 0", "every 0", words="every: must be an integer of at least 1")
    add("every not an integer", "every 2.5", words="every: expects an integer")
    add("peratom negative", "peratom -1", words="peratom: must be an integer of at least 1")
    add("peratom not a multiple of every", "every 2 peratom 3", words="peratom 3 must be a multiple of every 2")
    add("impactor without value", "impactor", words="impactor: needs 1 value")
    add("impactor of another style", "impactor nve", words="is nve, not peri/impactor")
    add("impactor missing", "impactor nope", words="fix nope does not exist")
    add("every given twice", "every 2 every 3", words="every: given twice")
    add("unknown keyword", "speed 3", words="Unknown fix peri/energy keyword 'speed'")
    add("lattice none 1.0 (as after read_restart)", "", pre="lattice none 1.0",
        words="requires a lattice command giving the particle spacing")
    add("run_style respa", "", pre="run_style respa 2 2", words="does not support run_style respa")
    add("atoms renumbered by delete_atoms", "", post="run 1\nregion c block INF 1.5 INF 1.5 INF INF units lattice\n"
        "delete_atoms region c\nrun 1", words="the atom IDs were renumbered")
    add("control: delete_atoms compress no", "", "accept", post="run 1\nregion c block INF 1.5 INF 1.5 INF INF "
        "units lattice\ndelete_atoms region c compress no\nrun 1")
    add("control: pair style peri/lps", "", "accept", post="run 10",
        deck=body(pair="peri/lps", coeff=f"pair_coeff * * 1.4e11 7.6e10 {DELTA} 0.01 0.0"))
    add("pair style peri/eps", "", words="or peri/lps",
        deck=body(pair="peri/eps", coeff=f"pair_coeff * * 1.4e11 7.6e10 {DELTA} 0.01 0.0 1e9"))
    add("no pair style", "", deck=body(pair=None), words="requires pair_style peri/pmb")
    add("atom style atomic", "", deck=atomic(), words="requires atom_style peri")
    for style in ("metal", "real"):
        out.append(Case("fix peri/energy", f"kinetic energy in {style} units", f"units {style}\nfix en all peri/energy",
                        units_body(style) + "fix en all peri/energy\nrun 10\n", "right", None, "f_en[1]",
                        units_body("si") + "fix en all peri/energy\nrun 10\n", UNIT_FACTORS[style][3]))
        out.append(Case("fix peri/energy", f"strain energy in {style} units", f"units {style}\nfix en all peri/energy",
                        units_body(style) + "fix en all peri/energy\nrun 10\n", "right", None, "f_en[2]",
                        units_body("si") + "fix en all peri/energy\nrun 10\n", UNIT_FACTORS[style][3]))
    return out


def checked_cases():
    """The other styles' unusual inputs whose results are checked, and the run set-ups they need."""
    out = []
    for style in ("metal", "real"):
        out.append(Case("fix peri/timestep", f"stable step in {style} units", f"units {style}\nfix dtc all peri/timestep",
                        units_body(style) + "fix dtc all peri/timestep\nrun 0\n", "right", None, "f_dtc[1]",
                        units_body("si") + "fix dtc all peri/timestep\nrun 0\n", UNIT_FACTORS[style][1]))
    base = body()
    for name, args in (("in-plane axis 0 1e200 0", "plane 2.5 2.5 1.5 1 0 0 0 1e200 0 3 2"),
                       ("in-plane axis 0 1e-200 0", "plane 2.5 2.5 1.5 1 0 0 0 1e-200 0 3 2"),
                       ("normal 1e200 0 0", "plane 2.5 2.5 1.5 1e200 0 0 0 1 0 3 2")):
        cmd = f"fix cut all peri/precut {args} units lattice"
        twin = "fix cut all peri/precut plane 2.5 2.5 1.5 1 0 0 0 1 0 3 2 units lattice"
        out.append(Case("fix peri/precut", f"{name}: the bonds of the ordinary axis", cmd, base + cmd + "\nrun 0\n",
                        "right", None, "f_cut[1]", base + twin + "\nrun 0\n"))
    add = adder(out, "fix peri/precut", "fix cut {group} peri/precut", lattice=True)
    seg = "segment 1 1 4 4 -1 4"
    add("run_style respa", seg, pre="run_style respa 2 2", words="does not support run_style respa")
    add("defined after a run (a run with pre no would skip it)", seg, "report", pre="run 0",
        words="defined after a run")
    add("body moved before the first run", seg, "report", pre="displace_atoms all move 0.5 0 0 units lattice",
        words="the atoms moved")
    add("segment whose length overflows", "segment -1e308 0 1e308 0 0 1 units box", words="segment length overflows")
    add("region named units", "random count 3 region units length 1 z -1 4 seed 3 units lattice", "accept",
        pre="region units block 0 5 0 5 INF INF units lattice")
    add = adder(out, "fix peri/impactor", "fix imp {group} peri/impactor", lattice=True)
    add("impactor thinner than its step", IMPACTOR.replace("length 0.02", "length 1e-9").replace(
        "velocity 10 0 0", "velocity 1000 0 0"), words="times its length per step")
    add("run_style respa", IMPACTOR, pre="run_style respa 2 2", words="does not support run_style respa")
    add("particle volumes left at 1", IMPACTOR, "report", deck=body(volume=False), words="far from the lattice spacing")
    add = adder(out, "fix peri/timestep", "fix dtc {group} peri/timestep")
    add("run_style respa", "", pre="run_style respa 2 2", words="does not support run_style respa")
    add("particle volumes left at 1", "set 0.5", "report", deck=body(volume=False), words="far from the lattice spacing")
    add("atoms renumbered by delete_atoms", "", post="run 1\nregion c block INF 1.5 INF 1.5 INF INF units lattice\n"
        "delete_atoms region c\nrun 1", words="the atom IDs were renumbered")
    add = adder(out, "compute crack/tip", "compute tip {group} crack/tip", between="thermo_style custom step c_tip[1]\n",
                lattice=True)
    add("damage run after its precut fix was removed", "seed 1 2 1 damage run",
        pre="fix cut all peri/precut segment 1 1 4 4 -1 4 units lattice", post="run 0\nunfix cut\nrun 0",
        words="the peri/precut fixes of earlier runs are gone")
    add("direction 0 1e200 0", "seed 1 2 1 direction 0 1e200 0", "accept")
    return out


def cases():
    return (precut_cases() + impactor_cases() + tip_cases() + timestep_cases() + pair_cases() + energy_cases()
            + checked_cases())


# ---- running -----------------------------------------------------------------------------------

def clean(text):
    """A LAMMPS message without 'ERROR: '/'WARNING: ' and the (source:line) it comes from."""
    text = re.sub(r"^(ERROR|WARNING)( on proc \d+)?: ", "", text.strip())
    return re.sub(r"\s*\([^()]*:\d+\)\s*$", "", text)


def worker(plugin, fd):
    """Runs the scripts sent on stdin (one JSON line each) and answers on fd, one JSON line each."""
    import lammps
    out = os.fdopen(fd, "w")
    for line in sys.stdin:
        job = json.loads(line)
        os.chdir(job["dir"])
        log = os.path.join(job["dir"], "log.lammps")
        lmp = lammps.lammps(cmdargs=["-log", log, "-screen", "none", "-nocite"])
        outcome, message, fatal = "ACCEPTED", "", False
        value = None
        try:
            lmp.commands_string(job["script"].replace("{plugin}", plugin))
            if job.get("probe"):
                lmp.command(f"variable pericrack_probe equal {job['probe']}")
                value = lmp.extract_variable("pericrack_probe")
        except lammps.MPIAbortException as e:    # error->one: the instance is gone
            outcome, message, fatal = "ERROR", clean(str(e).splitlines()[0]), True
        except Exception as e:
            outcome, message = "ERROR", clean(str(e).splitlines()[0])
        if not fatal:
            lmp.close()
        text = open(log).read().splitlines() if os.path.exists(log) else []
        # the Python module cuts error messages at 99 characters: the log has them whole
        errors = [clean(e) for e in text if e.startswith("ERROR")]
        if outcome == "ERROR" and errors:
            message = errors[-1]
        warns = [clean(w) for w in text if w.startswith("WARNING")]
        if outcome == "ACCEPTED" and warns:
            outcome, message = "WARNING", " / ".join(warns)
        out.write(json.dumps({"outcome": outcome, "message": message, "value": value}) + "\n")
        out.flush()
        if fatal:
            return


class Runner:
    """One worker process at a time; a case that kills it (CRASH) or does not answer within the
    time limit (HANG) is recorded, and the next case gets a fresh worker."""

    def __init__(self, plugin, timeout):
        self.plugin, self.timeout, self.proc = plugin, timeout, None
        self.tmp = tempfile.TemporaryDirectory(prefix="bad_inputs.")

    def start(self):
        r, w = os.pipe()
        self.err = open(os.path.join(self.tmp.name, "worker.err"), "w+")
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker", self.plugin, "--fd", str(w)],
                                     stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self.err,
                                     pass_fds=(w,), text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
        os.close(w)
        self.answers = os.fdopen(r)

    def stop(self):
        if self.proc:
            self.proc.kill()
            self.proc.wait()
            self.answers.close()
            self.proc = None

    def run(self, case, index):
        res = self.run_script(case.script, case.probe, index)
        if case.must == "right" and res["outcome"] in ("ACCEPTED", "WARNING"):
            twin = self.run_script(case.twin, case.probe, f"{index}twin")
            got, want = res.get("value"), twin.get("value")
            if got is not None and want is not None:
                want *= case.factor
                ok = math.isfinite(got) and abs(got - want) <= 1e-6 * abs(want)
                res["outcome"] = "RIGHT" if ok else "WRONG"
                res["message"] = f"{case.probe} = {got:.9g}, its twin's {want:.9g}" + \
                    (f" ({res['message']})" if res["message"] else "")
            else:
                res["outcome"] = "WRONG"
                res["message"] = f"twin: {twin['outcome']} {twin['message']}"
        return res

    def run_script(self, script, probe, index):
        if self.proc is None or self.proc.poll() is not None:
            self.stop()
            self.start()
        d = os.path.join(self.tmp.name, f"case{index}")
        os.makedirs(d, exist_ok=True)
        t0 = time.monotonic()
        try:
            self.proc.stdin.write(json.dumps({"script": script, "dir": d, "probe": probe}) + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            pass
        ready, _, _ = select.select([self.answers], [], [], self.timeout)
        line = self.answers.readline() if ready else ""
        seconds = time.monotonic() - t0
        if line:
            res = json.loads(line)
        elif not ready:
            self.stop()
            res = {"outcome": "HANG", "message": f"no answer within {self.timeout:g} s"}
        else:
            self.proc.wait()
            self.err.seek(0)
            tail = self.err.read().strip().splitlines()[-1:] or [""]
            res = {"outcome": "CRASH", "message": f"exit status {self.proc.returncode}: {tail[0]}"}
            self.stop()
        res["seconds"] = seconds
        return res

    def close(self):
        if self.proc:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)
        self.tmp.cleanup()


HOST_OUT_OF_RANGE = re.compile(r"Floating point number (\S+) in input script or data file is out of range")


def problem(case, res):
    """Why this outcome is not acceptable for this case, or None."""
    o, msg = res["outcome"], res["message"]
    if o in ("CRASH", "HANG"):
        return f"{o}: {msg}"
    if case.must == "error" and o != "ERROR":
        return f"must stop with an error, got {o}" + (f" ({msg})" if msg else "")
    if case.must == "report" and o == "ACCEPTED":
        return "must give an error or a warning, was accepted silently"
    if o == "WRONG":
        return f"a silent wrong result: {msg}"
    if case.must == "right" and o != "RIGHT":
        return f"must give its twin's result, got {o}: {msg}"
    if case.must == "accept" and o != "ACCEPTED":
        return f"a valid input, got {o}: {msg}"
    if case.words and o in ("ERROR", "WARNING") and case.words.lower() not in msg.lower():
        # LAMMPS 4Feb2025 and newer reject a number out of the double range themselves (naming it)
        # before the style sees it: a clear error as well
        m = HOST_OUT_OF_RANGE.search(msg)
        if not (o == "ERROR" and m and m.group(1) in case.script):
            return f"the message should contain '{case.words}': {msg}"
    return None


def run_cases(selected, plugin=DEFAULT_PLUGIN, timeout=20.0):
    runner = Runner(plugin, timeout)
    try:
        return [runner.run(c, i) for i, c in enumerate(selected)]
    finally:
        runner.close()


# ---- report ------------------------------------------------------------------------------------

def cell(text):
    return text.replace("|", "\\|").replace("\n", " <br> ")


OUTCOMES = ("ERROR", "WARNING", "ACCEPTED", "RIGHT", "WRONG", "CRASH", "HANG")


def markdown(selected, results, version):
    lines = ["# Reliability: what each style does with bad input", "",
             f"Generated by `{COMMAND}` (LAMMPS {version}); do not edit by hand.", "",
             "Each row is one input, run in a fresh LAMMPS instance on a 6 x 6 x 4 steel block "
             "(`tests/python/bad_inputs.py` holds the decks). *must*: `error` = it has to stop with an error "
             "(whose message contains the case's words, where it names them), `report` = an error "
             "or a warning, never silent, `accept` = a valid input (controls), `right` = an unusual "
             "input whose result is checked against its twin deck (the same body in si units, an "
             "axis of ordinary size). *outcome*: ERROR with the message's first line, WARNING with "
             "its text, ACCEPTED, RIGHT or WRONG (a silent wrong result) with the checked values, "
             "CRASH or HANG (WRONG, CRASH and HANG are never acceptable). `tests/python/test_bad_inputs.py` runs the list and fails on "
             "any problem.", ""]
    counts = collections.OrderedDict()
    for c, r in zip(selected, results):
        counts.setdefault(c.style, collections.Counter())[r["outcome"]] += 1
    lines += ["| style | cases | " + " | ".join(OUTCOMES) + " |", "|---|---|" + "---|" * len(OUTCOMES)]
    for style, cnt in counts.items():
        lines.append(f"| {style} | {sum(cnt.values())} | " +
                     " | ".join(str(cnt[k]) for k in OUTCOMES) + " |")
    total = collections.Counter(r["outcome"] for r in results)
    lines.append(f"| all | {len(results)} | " +
                 " | ".join(str(total[k]) for k in OUTCOMES) + " |")
    bad = [(c, r, problem(c, r)) for c, r in zip(selected, results) if problem(c, r)]
    lines += ["", f"Problems: {len(bad)}." + ("" if not bad else " " + "; ".join(
        f"{c.style}: {c.name}: {p}" for c, r, p in bad)), ""]
    style = None
    n = 0
    for c, r in zip(selected, results):
        if c.style != style:
            style = c.style
            lines += ["", f"## {style}", "", "| # | case | input | must | outcome | message |",
                      "|---|---|---|---|---|---|"]
        n += 1
        shown = "<br>".join(f"`{cell(l)}`" for l in c.shown.splitlines() if l.strip())
        lines.append(f"| {n} | {cell(c.name)} | {shown} | {c.must} | {r['outcome']} | {cell(r['message'])} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plugin", default=DEFAULT_PLUGIN)
    ap.add_argument("--write", metavar="FILE", help="write the markdown table to FILE")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds per case (default 20)")
    ap.add_argument("-k", dest="select", help="only cases whose style or name contains this")
    ap.add_argument("--worker", metavar="PLUGIN", help=argparse.SUPPRESS)
    ap.add_argument("--fd", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        return worker(a.worker, a.fd)
    selected = [c for c in cases() if not a.select or a.select in c.style + " " + c.name]
    results = run_cases(selected, os.path.abspath(a.plugin), a.timeout)
    import lammps
    lmp = lammps.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    version = lmp.version()
    lmp.close()
    text = markdown(selected, results, version)
    if a.write:
        pathlib.Path(a.write).write_text(text)
    else:
        print(text)
    bad = [f"{c.style}: {c.name}: {problem(c, r)}" for c, r in zip(selected, results) if problem(c, r)]
    for b in bad:
        print("PROBLEM", b, file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
