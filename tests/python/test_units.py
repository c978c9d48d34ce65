"""fix peri/timestep and fix peri/energy in LAMMPS unit styles other than si: the same body written
in metal and in real units must give the si twin's stable time step and energies, converted with
the physical constants (not with LAMMPS' own factors, which the styles must apply themselves)."""
import math

import pytest

from peri_setup import HORIZON_RATIO, RHO, S0, micromodulus
from test_impactor import thermo_rows

DX = 0.002
# per SI unit: length, time, mass, energy
KG_PER_GMOL = 1.66053906660e-27
UNITS = {
    "si": (1.0, 1.0, 1.0, 1.0),
    "metal": (1e10, 1e12, 1.0 / KG_PER_GMOL, 1.0 / 1.602176634e-19),          # A, ps, g/mol, eV
    "real": (1e10, 1e15, 1.0 / KG_PER_GMOL, 6.02214076e23 / 4184.0),          # A, fs, g/mol, kcal/mol
}


def twin(plugin, style):
    L, T, M, En = UNITS[style]
    dx = DX * L
    delta = HORIZON_RATIO * dx
    c = micromodulus(HORIZON_RATIO * DX) * En / L ** 7     # force / length^6
    rho = RHO * M / L ** 3
    v = 5.0 * L / T                                       # a velocity ramp that stretches the bonds
    return f"""units {style}
boundary s s s
atom_style peri
atom_modify map array
lattice sc {dx!r}
region box block -0.5 7.5 -0.5 5.5 -0.5 3.5 units lattice
create_box 1 box
create_atoms 1 box
pair_style peri/pmb
pair_coeff * * {c!r} {delta!r} {S0} 0.0
set group all density {rho!r}
set group all volume {dx ** 3!r}
velocity all ramp vx {-v!r} {v!r} x 0.0 {7 * dx!r} units box
neighbor {0.05 * dx!r} bin
plugin load {plugin}
fix 1 all nve
fix dtc all peri/timestep set 0.25
fix en all peri/energy
thermo_style custom step f_dtc[1] f_en[1] f_en[2] f_en[8]
thermo_modify format float %.17g
thermo 20
run 40
"""


@pytest.mark.parametrize("style", ["metal", "real"])
def test_other_unit_styles_match_their_si_twin(run, plugin, style):
    ref = thermo_rows(run(twin(plugin, "si"))[0])
    got = thermo_rows(run(twin(plugin, style))[0])
    L, T, M, En = UNITS[style]
    assert len(ref) == len(got) == 3
    # the strain energy of the last row is not zero: the ramp has stretched the bonds
    assert ref[-1]["f_en[2]"] > 1e-3 * ref[0]["f_en[1]"]
    for a, b in zip(ref, got):
        # LAMMPS' conversion constants carry 8 digits
        assert b["f_dtc[1]"] == pytest.approx(a["f_dtc[1]"] * T, rel=1e-6)
        assert b["f_en[1]"] == pytest.approx(a["f_en[1]"] * En, rel=1e-6)
        assert b["f_en[2]"] == pytest.approx(a["f_en[2]"] * En, rel=1e-6, abs=1e-9 * a["f_en[1]"] * En)
        # the budget's residual (the integrator's error) is the twin's
        assert b["f_en[8]"] == pytest.approx(a["f_en[8]"] * En, rel=1e-4, abs=1e-9 * a["f_en[1]"] * En)
    assert math.isfinite(got[-1]["f_en[1]"])
