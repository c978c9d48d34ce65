"""fix peri/impactor: momentum and energy balance, a wave-theory check, restart, MPI, bad input.

Geometry of most tests: a PMB steel block (2 mm spacing, SI units) with its -x face at x = -1 mm
(points at x = 0 ... ), hit along +x by a cylinder whose axis is x."""
import itertools
import math
import re

import numpy as np
import pytest

from conftest import warnings_of
from peri_setup import HORIZON_RATIO, RHO, E, block

DX = 0.002
VOL = DX ** 3                 # every particle's vfrac
PENALTY_K = 1.0e17            # force density per depth (N/m^4); contact-only stable dt ~ 5.7e-7 s


def thermo_rows(log):
    """All thermo rows of a log as dicts (every run block), keyed by the header words."""
    rows, header = [], None
    for line in log.splitlines():
        words = line.split()
        if words and words[0] == "Step":
            header = words
            continue
        if header and words and len(words) == len(header):
            try:
                vals = [float(w) for w in words]
            except ValueError:
                header = None
                continue
            rows.append(dict(zip(header, vals)))
        elif header and line.startswith("Loop time"):
            header = None
    return rows


def impactor_cmd(contact, center, radius, length, mass, velocity, axis="x", fid="imp", group="all"):
    c = "contact kinematic" if contact == "kinematic" else f"contact penalty {PENALTY_K}"
    return (f"fix {fid} {group} peri/impactor cylinder axis {axis} center {center[0]} {center[1]} {center[2]} "
            f"radius {radius} length {length} mass {mass} velocity {velocity[0]} {velocity[1]} "
            f"{velocity[2]} {c} units box\n")


MOMENTUM_OUT = """
variable px atom mass*vx*{vol}
variable py atom mass*vy*{vol}
variable pz atom mass*vz*{vol}
compute px all reduce sum v_px v_py v_pz
variable Px equal c_px[1]+{mass}*f_imp[4]
variable Py equal c_px[2]+{mass}*f_imp[5]
variable Pz equal c_px[3]+{mass}*f_imp[6]
"""

# an oblique hit of a 8 x 8 x 8 block (14 mm cube) by a 10 mm diameter cylinder whose rim lies
# inside the face, so flat face, rim and side all touch particles
OBLIQUE = dict(center=(-0.0151, 0.0045, 0.0075), radius=0.005, length=0.03, mass=0.05,
               velocity=(60.0, 4.0, -3.0))


# the same block hit by the curved side of a cylinder lying along z, off-centre in y, so that the
# contact normals turn in the xy plane
SIDE_ON = dict(center=(-0.0111, 0.004, 0.007), radius=0.01, length=0.03, mass=0.05,
               velocity=(60.0, 4.0, -3.0), axis="z")


def oblique_script(plugin, contact, s0=0.01, dt=1e-7, extra_out="", geom=OBLIQUE):
    s = block(8, 8, 8, dx=DX, plugin=plugin, s0=s0)
    s += f"timestep {dt}\nfix 1 all nve\n"
    s += impactor_cmd(contact, **geom)
    s += MOMENTUM_OUT.format(vol=VOL, mass=OBLIQUE["mass"])
    s += extra_out
    return s


@pytest.mark.parametrize("contact", ["kinematic", "penalty"])
@pytest.mark.parametrize("geom", ["face-on", "side-on"])
def test_momentum_conserved_every_step(run, plugin, contact, geom):
    g = OBLIQUE if geom == "face-on" else SIDE_ON
    m = g["mass"]
    # an independent check of the kinematic projection: at the end of each step no particle lies
    # deeper than round-off inside the cylinder the fix reports (axis x or z)
    r, h = g["radius"], g["length"] / 2
    # the centre through equal-style variables: newer hosts refuse a global f_imp[k] in an atom-style one
    inside = "variable cx equal f_imp[1]\nvariable cy equal f_imp[2]\nvariable cz equal f_imp[3]\n"
    if g.get("axis", "x") == "x":
        inside += (f"variable ins atom (abs(x-v_cx)<{h}-1e-12)*"
                   f"((y-v_cy)^2+(z-v_cz)^2<({r}-1e-12)^2)\n")
    else:
        inside += (f"variable ins atom (abs(z-v_cz)<{h}-1e-12)*"
                   f"((x-v_cx)^2+(y-v_cy)^2<({r}-1e-12)^2)\n")
    inside += "compute ins all reduce sum v_ins\n"
    s = oblique_script(plugin, contact, extra_out=inside, geom=g)
    s += ("thermo_style custom step v_Px v_Py v_Pz c_px[1] c_px[2] c_px[3] f_imp[4] f_imp[10] c_ins f_imp[11] "
          "f_imp[12] f_imp[13] f_imp[14] f_imp[5] f_imp[6]\n"
          "thermo_modify format float %20.15g\nthermo 1\nrun 300\n")
    log, _ = run(s)
    rows = thermo_rows(log)
    assert len(rows) == 301
    v0 = g["velocity"]
    p0 = [m * v for v in v0]
    pscale = m * math.sqrt(sum(v * v for v in v0))
    worst = max(abs(row[k] - p0[i]) for row in rows for i, k in enumerate(("v_Px", "v_Py", "v_Pz")))
    # velocity Verlet with equal and opposite kicks (penalty) and the joint impulse solve
    # (kinematic) both conserve momentum exactly: only round-off of sums over 512 particles remains
    assert worst < 1e-11 * pscale, worst / pscale
    # the test is not vacuous: contact happened and a good part of the momentum went into the body
    assert max(row["f_imp[10]"] for row in rows) >= 5
    assert rows[-1]["c_px[1]"] > 0.2 * p0[0]
    assert rows[-1]["f_imp[4]"] < 0.8 * v0[0]
    if geom == "side-on":
        # the axis (y = 4 mm) is below the block's mid-height (7 mm): most contact normals point
        # to +y, so the block is pushed towards +y while the impactor itself had vy > 0 already
        assert rows[-1]["c_px[2]"] > 0.005 * p0[0]
    # kinetic energy and impulse against the body, not the fix's own state: the body's momentum
    # from its particles' velocities and masses rho V (c_px) is what the impactor lost, so the
    # impulse it took is minus that, and its kinetic energy is |p0 - P_body|^2 / 2M
    assert rows[-1]["f_imp[11]"] < 0.9 * 0.5 * m * sum(v * v for v in v0)    # it did slow down
    for row in rows[::25]:
        pb = (row["c_px[1]"], row["c_px[2]"], row["c_px[3]"])
        left = [p0[k] - pb[k] for k in range(3)]
        assert row["f_imp[11]"] == pytest.approx(sum(x * x for x in left) / (2 * m), rel=1e-9)
        for k in range(3):
            assert row[f"f_imp[{12 + k}]"] == pytest.approx(-pb[k], rel=0, abs=1e-11 * pscale)
    if contact == "kinematic":
        assert all(row["c_ins"] == 0 for row in rows)
    else:
        assert max(row["c_ins"] for row in rows) > 0    # penalty contact needs some penetration


def test_energy_conserved_penalty(run, plugin):
    """Penalty contact, no bond breaking: elastic + kinetic + impactor + contact energy stays put.

    The PMB pair style tallies energy per unit volume of the particle (pe * vfrac is the energy),
    and thermo's ke uses rmass = density, so both are recomputed with vfrac here."""
    s = oblique_script(plugin, "penalty", s0=1.0, dt=5e-8)
    s += (f"variable ke atom 0.5*mass*{VOL}*(vx*vx+vy*vy+vz*vz)\ncompute ke all reduce sum v_ke\n"
          f"variable etot equal pe*{VOL}+c_ke+f_imp[11]+f_imp[15]\n"
          "thermo_style custom step v_etot pe c_ke f_imp[11] f_imp[15] f_imp[10]\n"
          "thermo_modify format float %20.15g\nthermo 10\nrun 1200\n")
    log, _ = run(s)
    rows = thermo_rows(log)
    e0 = rows[0]["v_etot"]
    assert e0 == pytest.approx(0.5 * OBLIQUE["mass"] * sum(v * v for v in OBLIQUE["velocity"]), rel=1e-12)
    # energy really moved between the stores: the impactor lost much of its kinetic energy
    assert min(row["f_imp[11]"] for row in rows) < 0.8 * e0
    assert max(row["f_imp[15]"] for row in rows) > 1e-3 * e0
    drift = max(abs(row["v_etot"] - e0) for row in rows) / e0
    # velocity Verlet: bounded O((omega dt)^2) error; dt = 5e-8 s is ~1/7 of the PD limit here.
    # Measured: 1.8e-4 (5.4e-4 at dt = 1e-7, i.e. about dt^2).
    assert drift < 1e-3, drift


def lattice_c11_ratio(ratio=HORIZON_RATIO):
    """Discrete/continuum C11 of bond-based PMB on a simple cubic lattice (independent of the fix).

    Uniaxial strain eps along x stretches bond xi by eps xi_x^2/|xi|^2, so C11 = c/2 * sum_j
    xi_x^4/|xi|^3 V_j with PMB's linear volume scaling of bonds within half a spacing of the
    horizon. The continuum integral is c pi delta^4 / 10 (= 1.2 E = K + 4G/3 at nu = 1/4)."""
    n = int(ratio) + 1
    s = 0.0
    for i, j, k in itertools.product(range(-n, n + 1), repeat=3):
        r = math.sqrt(i * i + j * j + k * k)
        if r == 0.0 or r > ratio:
            continue
        scale = (ratio + 0.5 - r) if abs(r - ratio) <= 0.5 else 1.0
        s += i ** 4 / r ** 3 * scale
    return s / (math.pi * ratio ** 4 / 5.0)


@pytest.mark.parametrize("contact", ["kinematic", "penalty"])
def test_column_impact_against_wave_theory(run, plugin, contact):
    """Rigid mass on the end of a long column, periodic laterally (uniaxial strain).

    Theory: p = rho c_d v and v = v0 exp(-rho A c_d t / M) until the wave returns (2L/c_d).
    Tolerances: (i) discreteness: on this lattice (delta = 3.015 dx, PMB's volume scaling) C11 is
    lattice_c11_ratio() = 0.854 of the continuum, so the model's long-wave c_d is 0.924 * 5353 =
    4947 m/s; against the continuum 5353 m/s we allow 10%. (ii) PD dispersion: the step load
    rings behind the front (about +-2% at a few microseconds period) and the front has a rise
    time of a few delta/c_d; we skip the first 5 us and allow 4% pointwise on the pressure
    (kinematic), 2.5% on the decay rate (a time integral, hence smooth), 4% on the speed
    implied by v(t)/v0 from 10 us on (penalty: 5% from 15 us on). (iii) surface effects:
    the end layer has incomplete families (softer skin of one horizon), a small bias (~1%).
    Penalty contact lets the end layer bounce (the force chatters), so only its decay rate is
    checked."""
    ny = 8        # lateral period 16 mm > 2 delta, so no bond sees two images of a particle
    nx = 60       # 118 mm: the wave is back after ~47 us
    mass, v0 = 0.3, 10.0
    area = (ny * DX) ** 2
    s = block(nx, ny, ny, dx=DX, plugin=plugin, s0=1.0, boundary="s p p")
    s += "timestep 1e-7\nfix 1 all nve\n"
    # front face 0.1 um before the end particles at x = 0; radius covers the whole period
    s += impactor_cmd(contact, (-0.0100001, 0.007, 0.007), 0.05, 0.02, mass, (v0, 0, 0))
    s += "thermo_style custom step f_imp[4] f_imp[7]\nthermo_modify format float %20.15g\nthermo 1\nrun 400\n"
    log, _ = run(s)
    rows = thermo_rows(log)
    c_cont = math.sqrt(1.2 * E / RHO)
    assert c_cont == pytest.approx(5353, rel=2e-4)
    c_lat = c_cont * math.sqrt(lattice_c11_ratio())
    assert c_lat == pytest.approx(4947, rel=1e-3)

    window = [r for r in rows if r["Step"] >= 50]
    # decay rate: least-squares slope of ln v over the window
    ts = [r["Step"] * 1e-7 for r in window]
    ls = [math.log(r["f_imp[4]"]) for r in window]
    tm, lm = sum(ts) / len(ts), sum(ls) / len(ls)
    slope = sum((t - tm) * (l - lm) for t, l in zip(ts, ls)) / sum((t - tm) ** 2 for t in ts)
    c_decay = -slope * mass / (RHO * area)
    assert c_decay == pytest.approx(c_lat, rel=0.025)
    assert c_decay == pytest.approx(c_cont, rel=0.10)
    # and the velocity itself follows the exponential: the speed implied by v(t)/v0 at each time
    # (after the front's rise time, which delays the decay by a few delta/c_d) is c_d
    for r in window[50 if contact == "kinematic" else 100::10]:
        t = r["Step"] * 1e-7
        c_t = -mass * math.log(r["f_imp[4]"] / v0) / (RHO * area * t)
        assert c_t == pytest.approx(c_lat, rel=0.04 if contact == "kinematic" else 0.05), r["Step"]
    if contact == "kinematic":
        for r in window:
            p = -r["f_imp[7]"] / area
            assert p == pytest.approx(RHO * c_lat * r["f_imp[4]"], rel=0.04), r["Step"]
            assert p == pytest.approx(RHO * c_cont * r["f_imp[4]"], rel=0.10), r["Step"]


FINAL_OUT = ("variable xs atom x\ncompute xs all reduce sum v_xs\n"
             "thermo_style custom step v_Px c_px[1] c_px[2] c_xs f_imp[1] f_imp[4] f_imp[5] f_imp[7] "
             "f_imp[10] f_imp[12] f_imp[15]\nthermo_modify format float %20.15g\nthermo 50\n")


def close(a, b, rel):
    for k in a:
        assert b[k] == pytest.approx(a[k], rel=rel, abs=rel * 1e-6 + 1e-300), k


@pytest.mark.parametrize("contact", ["kinematic", "penalty"])
def test_restart_continues_uninterrupted_run(run, plugin, contact):
    base = oblique_script(plugin, contact) + FINAL_OUT
    ref, _ = run(base + "run 200\n")
    first, wd = run(base + "run 80\nwrite_restart imp.restart\n")
    restart_file = wd / "imp.restart"
    assert restart_file.exists()
    cont = (f"plugin load {plugin}\nread_restart {restart_file}\nneighbor 0.0001 bin\n"
            # PMB reads the lattice spacing, which restart files do not keep
            f"lattice sc {DX}\n"
            f"timestep 1e-7\nfix 1 all nve\n" + impactor_cmd(contact, **OBLIQUE) +
            MOMENTUM_OUT.format(vol=VOL, mass=OBLIQUE["mass"]) + FINAL_OUT + "run 120\n")
    second, _ = run(cont)
    a = thermo_rows(ref)[-1]
    b = thermo_rows(second)[-1]
    assert a["Step"] == b["Step"] == 200
    # the impactor must have been in contact across the restart for this to mean anything
    mid = [r for r in thermo_rows(ref) if r["Step"] == 100][0]
    assert mid["f_imp[10]"] > 0 and a["f_imp[4]"] < 0.9 * OBLIQUE["velocity"][0]
    # same arithmetic except summation order after re-reading the atoms: round-off only
    close(a, b, 1e-9)


@pytest.mark.parametrize("contact", ["kinematic", "penalty"])
def test_ranks_agree(run, plugin, contact):
    s = oblique_script(plugin, contact) + FINAL_OUT + "run 100\n"
    finals = [thermo_rows(run(s, nprocs=n)[0])[-1] for n in (1, 2, 4)]
    assert finals[0]["f_imp[10]"] > 0
    for other in finals[1:]:
        close(finals[0], other, 1e-9)


def bad(plugin, fix_args, pre="", post="run 0\n"):
    s = block(4, 4, 4, dx=DX, plugin=plugin) + "fix 1 all nve\n" + pre
    return s + f"fix imp all peri/impactor {fix_args}\n" + post


GOOD = "cylinder axis x center -0.02 0.003 0.003 radius 0.004 length 0.02 mass 1 velocity 10 0 0 units box"


@pytest.mark.parametrize("args,pattern", [
    (GOOD.replace("mass 1", "mass 0"), r"mass must be positive"),
    (GOOD.replace("mass 1", "mass -2"), r"mass must be positive"),
    (GOOD.replace("radius 0.004", "radius 0"), r"radius must be positive"),
    (GOOD.replace("length 0.02", "length -0.1"), r"length must be positive"),
    (GOOD.replace("axis x", "axis w"), r"axis must be x, y or z.*'w'"),
    (GOOD.replace(" velocity 10 0 0", ""), r"missing keyword.*velocity"),
    (GOOD.replace(" mass 1", "").replace(" axis x", ""), r"missing keyword.*axis.*mass"),
    (GOOD.replace("mass 1", "mass nan"), r"mass: expects a number, not 'nan'"),
    (GOOD.replace("velocity 10 0 0", "velocity 10 inf 0"), r"velocity: expects a number, not 'inf'"),
    (GOOD.replace("radius 0.004", "radius"), r"radius: expects a number, not 'length'"),
    (GOOD.replace(" units box", "").replace("velocity 10 0 0", "velocity 10 0"), r"velocity: needs 3 value"),
    (GOOD.replace("velocity 10 0 0", "velocity 10 0"), r"velocity: expects a number, not 'units'"),
    (GOOD.replace("cylinder", "sphere"), r"geometry cylinder only.*'sphere'"),
    (GOOD + " contact glue", r"contact must be kinematic or penalty.*'glue'"),
    (GOOD + " contact penalty -1", r"penalty K must be positive"),
    (GOOD + " contact penalty", r"contact: needs 2 value"),
    (GOOD.replace("units box", "units meters"), r"units must be box or lattice.*'meters'"),
    (GOOD + " spin 3", r"Unknown fix peri/impactor keyword 'spin'"),
    ("", r"geometry keyword missing"),
    (GOOD.replace("axis x", "axis x axis y"), r"axis: given twice"),
    (GOOD + " contact kinematic contact penalty 1e16", r"contact: given twice"),
    (GOOD.replace("mass 1", "mass 1 mass 2"), r"mass: given twice"),
    (GOOD + " units lattice", r"units: given twice"),
])
def test_bad_input(fails, plugin, args, pattern):
    assert re.search(pattern, fails(bad(plugin, args)), re.IGNORECASE)


def test_empty_group(fails, plugin):
    msg = fails(bad(plugin, GOOD, pre="group nobody id 99999\n").replace("fix imp all", "fix imp nobody"))
    assert re.search(r"group nobody has no atoms", msg)


def test_atom_style_without_vfrac(fails, plugin):
    s = (f"units si\natom_style atomic\nlattice sc {DX}\nregion b block 0 4 0 4 0 4\ncreate_box 1 b\n"
         f"create_atoms 1 box\nmass 1 1.0\nplugin load {plugin}\nfix imp all peri/impactor {GOOD}\n")
    assert re.search(r"requires an atom style with rmass and vfrac", fails(s))


def test_penalty_timestep_guard(fails, plugin):
    # K = 1e20 N/m^4 on steel: omega = sqrt(K/rho) ~ 1.1e8 /s, stable below ~1.8e-8 s
    msg = fails(bad(plugin, GOOD + " contact penalty 1e20", pre="timestep 1e-7\n"))
    assert re.search(r"timestep 1e-07 too large for contact penalty", msg)
    m = re.search(r"allowed is [0-9.]+ of that, i\.e\. ([0-9.e+-]+)", msg)
    allowed = float(m.group(1))
    assert 0.3 * 2 / math.sqrt(1e20 / RHO) < allowed < 2 / math.sqrt(1e20 / RHO)


def test_non_finite_state_names_step(fails, plugin):
    # particles of density 1e300 rushing at 1e20 m/s into the impactor on the first step: their
    # momentum overflows the impactor's balance (a position drifting by 1.7e308 per step, the
    # older form of this test, now stops earlier at the step-length guard, see
    # test_tunnelling_impactor_is_refused)
    args = GOOD.replace("center -0.02", "center -0.0095")
    pre = "timestep 1e-30\nset group all density 1e300\nvelocity all set -1e20 0 0 units box\n"
    msg = fails(bad(plugin, args, pre=pre, post="run 3\n"))
    assert re.search(r"non-finite impactor .* at step 1\b", msg)
    msg = fails(bad(plugin, GOOD.replace("velocity 10", "velocity 1.7e308"), pre="timestep 1.0\n"))
    assert "particle spacings per step" in msg


def test_overlap_warning_and_lattice_units(run, plugin):
    # lattice units: centre 3 spacings inside the block's -x face (points at x = 0..3)
    s = block(4, 4, 4, dx=DX, plugin=plugin) + "fix 1 all nve\n"
    s += ("fix imp all peri/impactor cylinder axis x center -7 1.5 1.5 radius 10 length 20 mass 1 "
          "velocity 0 0 0\nthermo_style custom step f_imp[1] f_imp[10]\nthermo_modify format float %20.15g\n"
          "run 0\n")
    log, _ = run(s)
    w = [x for x in warnings_of(log) if "overlapping" in x]
    assert w and "lattice spacing" in w[0]
    # front face at -7 + 10 = 3 lattice spacings = 6 mm, the side far away (radius 10): the
    # deepest points, at x = 0, are 3 spacings from the face
    row = thermo_rows(log)[0]
    assert row["f_imp[1]"] == pytest.approx(-7 * DX, rel=1e-12)
    assert float(re.search(r"overlapping the body by ([0-9.e+-]+)", w[0]).group(1)) == pytest.approx(3 * DX)
    # a body clear of the impactor gives no warning; a quarter spacing of overlap does
    log, _ = run(s.replace("center -7", "center -11"))
    assert not [x for x in warnings_of(log) if "overlapping" in x]
    log, _ = run(s.replace("center -7", "center -9.75"))
    w = [x for x in warnings_of(log) if "overlapping" in x]
    assert w and float(re.search(r"overlapping the body by ([0-9.e+-]+)", w[0]).group(1)) == pytest.approx(0.25 * DX)


def through_block(plugin, v, dt, steps, pre="", post=""):
    """The small impactor of GOOD (radius 2 spacings) thrown along x into an 8-spacing block."""
    s = block(8, 8, 8, dx=DX, plugin=plugin) + f"fix 1 all nve\ntimestep {dt}\n" + pre
    s += (f"fix imp all peri/impactor cylinder axis x center -0.012 0.007 0.007 radius 0.004 length 0.02 "
          f"mass 0.05 velocity {v} 0 0 units box\n")
    s += f"thermo_style custom step f_imp[4]\nthermo_modify format float %.15g\n{post}run {steps}\n"
    return s


def test_tunnelling_impactor_is_refused(fails, plugin):
    """30000 m/s at dt 1e-7 moves 1.5 spacings per step: it used to pass through the block losing
    35 m/s (momentum transfer 78 % short of a converged run); now an error at setup."""
    msg = fails(through_block(plugin, 30000.0, 1e-7, 10))
    assert "moves 1.5 particle spacings per step" in msg and "tunnels" in msg
    m = re.search(r"use timestep ([0-9.e+-]+) or less", msg)
    assert m and float(m.group(1)) * 30000.0 == pytest.approx(0.1 * DX, rel=1e-5)


def test_an_impactor_thinner_than_its_step_is_refused(fails, run, plugin):
    """A disc 1 um thick moving 5 um per step (50 m/s at 1e-7 s, 0.0025 spacings) passed through
    the block without a contact: the step is now measured against the impactor's own length too."""
    thin = through_block(plugin, 50.0, 1e-7, 10).replace("length 0.02", "length 1e-6")
    msg = fails(thin)
    assert "moves 5 times its length per step" in msg and "tunnels" in msg
    run(through_block(plugin, 50.0, 1e-7, 2))    # the usual impactor at that speed is fine


def test_a_forgotten_volume_warns(run, plugin):
    """PERI's default particle volume is 1 (m^3 in si): without `set ... volume` the forces are
    10^8 times too large at a 2 mm spacing, and the run diverged without a word before a crash."""
    deck = through_block(plugin, 10.0, 1e-8, 1)
    assert "volume" in deck
    no_volume = "\n".join(line for line in deck.splitlines() if "volume" not in line) + "\n"
    log = run(no_volume)[0]
    assert "particle volumes 1 to 1 are far from the lattice spacing cubed" in log
    assert "far from the lattice spacing cubed" not in run(deck)[0]


def test_time_step_change_is_checked_too(fails, run, plugin):
    """A typed step fine for the impactor (0.005 spacings) that fix peri/timestep then raises to
    0.9 x the PMB limit: at 10 km/s that is more than a spacing per step, refused at the change."""
    ok = through_block(plugin, 10000.0, 1e-9, 2)
    run(ok)
    msg = fails(ok.replace("fix 1 all nve\n", "fix 1 all nve\nfix dtc all peri/timestep set 0.9\n"))
    assert "particle spacings per step" in msg and "tunnels" in msg


def final_speed(log):
    return thermo_rows(log)[-1]["f_imp[4]"]


def test_step_length_warning_marks_where_momentum_transfer_degrades(run, plugin):
    """3000 m/s through the block, the same 20 us at three time steps. At 0.05 spacings per step
    (no warning) the impactor's speed loss is within 1 % of a run at 0.02; at 0.4 spacings per
    step (warned, still run) it falls short by more than that (29Sep2021: more than 5 %;
    4Jul2026, whose stock pair breaks bonds by another rule: 1.4 %, 348.3 against 353.4 m/s)."""
    v, span = 3000.0, 30 * DX / 3000.0
    losses, warned = {}, {}
    for frac in (0.02, 0.05, 0.4):
        dt = frac * DX / v
        log, _ = run(through_block(plugin, v, dt, int(round(span / dt))))
        losses[frac] = v - final_speed(log)
        warned[frac] = [w for w in warnings_of(log) if "particle spacings per step" in w]
    assert losses[0.02] > 100.0    # the block did slow it down
    assert not warned[0.02] and not warned[0.05]
    assert abs(losses[0.05] / losses[0.02] - 1) < 0.01
    assert warned[0.4] and "0.4 particle spacings per step" in warned[0.4][0]
    assert losses[0.4] < 0.99 * losses[0.02]


@pytest.mark.parametrize("contact, resort", [("kinematic", False), ("penalty", False), ("kinematic", True)])
def test_per_atom_contact_force_is_the_body_momentum_change(run, plugin, contact, resort):
    """The per-atom contact force (f_imp per-atom array, force units) against the body's momentum
    from its particles' velocities: the internal forces cancel, so the body's momentum changes per
    step by dt times the summed contact force (kinematic: the impulse of the step; penalty: the
    velocity-Verlet average of the forces at both ends of the step). resort: a neighbour build and
    a sort of the atoms every step, which move the particles of the last step's contacts to other
    indices (the kinematic contact clears only those between two builds)."""
    dt = 1e-7
    s = oblique_script(plugin, contact, dt=dt)
    if resort:
        # bins a third of a spacing wide: particles the impactor pushes change bins, and the sort
        # moves them to other indices
        s += f"atom_modify sort 1 {DX / 3}\nneigh_modify every 1 delay 0 check no\n"
    s += ("compute fc all reduce sum f_imp[1] f_imp[2] f_imp[3]\n"
          "thermo_style custom step c_px[1] c_px[2] c_px[3] c_fc[1] c_fc[2] c_fc[3] f_imp[10]\n"
          "thermo_modify format float %20.15g\nthermo 1\n"
          "dump d all custom 20 f.txt id f_imp[1] f_imp[2] f_imp[3]\nrun 200\n")
    log, wd = run(s)
    rows = thermo_rows(log)
    assert len(rows) == 201
    worst, scale = 0.0, max(abs(r["c_fc[1]"]) for r in rows) * dt
    assert scale > 0
    for a, b in zip(rows, rows[1:]):
        for k in (1, 2, 3):
            dp = b[f"c_px[{k}]"] - a[f"c_px[{k}]"]
            f = b[f"c_fc[{k}]"] if contact == "kinematic" else 0.5 * (a[f"c_fc[{k}]"] + b[f"c_fc[{k}]"])
            worst = max(worst, abs(dp - f * dt))
    assert worst < 1e-9 * scale, worst / scale
    # only particles in contact carry a force (kinematic: the approaching ones among them)
    hits = []
    for k in range(11):
        f = frame(wd / "f.txt", k)
        hits.append(int(np.count_nonzero(np.any(f[:, 1:] != 0, axis=1))))
        assert hits[-1] <= rows[20 * k]["f_imp[10]"]
    assert max(hits) >= 5


def frame(path, k=-1):
    """Frame k of a dump (default: the last) as an array (rows in file order)."""
    text = path.read_text().split("ITEM: ATOMS")[1:][k].split("ITEM:")[0].splitlines()[1:]
    return np.array([list(map(float, l.split())) for l in text if l.strip()])


def test_per_atom_contact_force_ranks_agree(run, plugin):
    # atoms are numbered differently on different rank counts: compare them by position
    s = oblique_script(plugin, "kinematic") + ("dump d all custom 80 f.txt x y z f_imp[1] f_imp[2] f_imp[3]\n"
                                               "dump_modify d format float %.15g\nrun 80\n")
    outs = []
    for n in (1, 2, 4):
        _, wd = run(s, nprocs=n)
        a = frame(wd / "f.txt")
        outs.append(a[np.lexsort(np.round(a[:, :3].T / DX, 3))])
    for other in outs[1:]:
        assert np.allclose(outs[0][:, :3], other[:, :3], rtol=0, atol=1e-9 * DX)
        assert np.allclose(outs[0][:, 3:], other[:, 3:], rtol=1e-9, atol=1e-9 * np.abs(outs[0][:, 3:]).max())
    assert np.count_nonzero(outs[0][:, 3]) > 0


def test_global_fix_value_in_an_atom_style_variable(run, fails, plugin):
    """An atom-style variable reads the impactor's global f_imp[1] directly on 29Sep2021; on
    4Feb2025 and 4Jul2026 f_imp[1] there is the per-atom contact force (the fix has both: the
    hosts pick the per-atom column, and refuse a global-only fix value). Through an equal-style
    variable the global value works on every host (as the test above does)."""
    from conftest import host
    g = OBLIQUE
    base = oblique_script(plugin, "kinematic", geom=g)
    direct = base + "variable d atom x-f_imp[1]\ncompute d all reduce max v_d\nthermo_style custom step c_d\nrun 1\n"
    # 29Sep2021: x minus the impactor's x; newer hosts: x minus the particle's contact force
    # (zero before contact), so the maximum is the largest x
    log, _ = run(direct)
    vals = [r["c_d"] for r in thermo_rows(log)]
    if host()["atom_variable_takes_global_fix"]:    # the impactor's centre is at x = -15.1 mm
        assert vals[-1] == pytest.approx(7 * DX - g["center"][0], abs=1e-5)
    else:
        assert vals[-1] == pytest.approx(7 * DX, rel=1e-6)
    via = base + ("variable cx equal f_imp[1]\nvariable d atom x-v_cx\ncompute d all reduce max v_d\n"
                  "thermo_style custom step c_d\nrun 1\n")
    log, _ = run(via)
    assert "Loop time" in log
