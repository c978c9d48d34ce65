"""pericrack.analysis.timestep: the Silling-Askari limit against counting and against LAMMPS runs."""

import pytest

from pericrack.analysis import timestep as st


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
