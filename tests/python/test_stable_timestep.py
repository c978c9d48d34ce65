"""tools/stable_timestep.py: the Silling-Askari limit against counting and against LAMMPS runs."""
import math
import pathlib
import re
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tools"))
import stable_timestep as st  # noqa: E402
from peri_setup import block  # noqa: E402


def test_family_sizes_by_counting_lattice_points():
    # integer points with 0 < i^2 + j^2 + k^2 <= m^2, counted directly
    for m in (2.0, 3.015, 4.0):
        n = int(m) + 1
        count = sum(1 for i in range(-n, n + 1) for j in range(-n, n + 1) for k in range(-n, n + 1)
                    if 0 < i * i + j * j + k * k <= m * m + 1e-12)
        assert len(st.family(1.0, m, "sc")) == count
    assert len(st.family(0.001, 0.003015)) == 122     # the notes' interior family size


def test_scaling_and_the_papers_step():
    dt1, _ = st.stable_timestep(0.001, 3.015, 191e9, 8000)
    dt2, _ = st.stable_timestep(0.002, 3.015, 191e9, 8000)
    assert dt2 / dt1 == pytest.approx(2.0, rel=1e-12)          # dt ~ dx at fixed m
    dt3, _ = st.stable_timestep(0.001, 3.015, 4 * 191e9, 8000)
    assert dt1 / dt3 == pytest.approx(2.0, rel=1e-12)          # dt ~ 1/sqrt(E)
    assert 1.7e-7 < dt1 < 2.0e-7                               # notes: about 1.8e-7 s
    assert 0.4 < 8.7e-8 / dt1 < 0.5                            # the paper runs at about half of it


def energy_run(run, factor, steps):
    dt = factor * st.stable_timestep(0.002, 3.015, 191e9, 8000)[0]
    script = block(10, 10, 10, 0.002, s0=1.0, boundary="p p p") + f"""
velocity all create 1e20 4928 dist gaussian
fix 1 all nve
timestep {dt}
thermo {steps // 10}
thermo_style custom step etotal
thermo_modify format float %.6g lost ignore
run {steps}
"""
    log, _ = run(script)
    return [float(v) for v in re.findall(r"^\s+\d+\s+(\S+)\s*$", log, re.M)]


def test_limit_is_stable_in_lammps_and_not_far_from_the_real_one(run):
    """Below the limit velocity Verlet stays bounded; the criterion is sufficient, not sharp:
    a periodic block with all modes excited goes unstable between 2 and 2.2 times it, so at
    3 times it LAMMPS must lose control of the energy."""
    e = energy_run(run, 0.9, 1000)
    assert max(e) < 1.2 * e[0]
    e = energy_run(run, 3.0, 400)
    assert len(e) < 11 or not all(math.isfinite(v) for v in e) or max(e) > 100 * e[0]
