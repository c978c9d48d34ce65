"""pericrack.studies.stability: what it reads from a run's screen output."""

import pytest

from pericrack.studies import stability as st

KW = ("KW: dx 0.002 atoms 25495 notch cut nz 5 dt 1.74e-07 (0.459 x stable 3.794e-07) steps 675 "
      "sample 25 notch x 0.0255 tip y 0.0495 c 1 delta 0.00603 s0 0.01\nTotal wall time: 0:00:04\n")


def test_completed_run_from_the_kw_line():
    r = st.parse_output(KW, 0)
    assert r["completed"] and r["error"] is None
    assert (r["natoms"], r["dt"], r["dt_crit"]) == (25495, 1.74e-07, 3.794e-07)


def test_run_stopped_by_the_time_step_guard_before_the_kw_line():
    """The guard stops the deck at its `timestep` command, before the KW line: the step and the
    limit come from the guard's message (the table showed '-' for dt / dt_crit)."""
    out = ("ERROR: Fix peri/timestep: timestep 3.95455e-07 is 1.042 x the stable time step 3.79413e-07 "
           "of bond-based PMB (Silling-Askari, atom 14046), above limit 1; use timestep 3.79413e-07 or "
           "less (src/fix_peri_timestep.cpp:123)\n")
    r = st.parse_output(out, 1)
    assert not r["completed"] and r["error"].startswith("Fix peri/timestep: timestep 3.95455e-07")
    assert r["dt"] / r["dt_crit"] == pytest.approx(1.042, abs=5e-4)


def test_run_stopped_by_the_contact_guard_names_the_step_only():
    out = ("WARNING: something (src/x.cpp:1)\nERROR: Fix peri/impactor: timestep 1.74e-07 too large for "
           "contact penalty K = 3.96337e+17: the contact alone is stable below 2.1e-07\n")
    r = st.parse_output(out, 1)
    assert r["dt"] == 1.74e-07 and "dt_crit" not in r
    assert r["warnings"] == ["something"]
