"""pericrack.analysis.untracked reads the dumps' run-damage column by name."""

from pericrack.analysis import untracked as uc

BASE = ["id", "type", "x", "y", "z", "vx", "vy", "vz", "c_dmg"]
IMP = ["f_imp[1]", "f_imp[2]", "f_imp[3]"]


def test_run_damage_column_is_the_precut_column_not_the_last():
    # the Kalthoff-Winkler dumps end with the impactor's contact force: the last column is not damage
    assert uc.run_damage_column(BASE + ["f_mc[2]"] + IMP) == 9
    assert uc.run_damage_column(BASE + ["f_notch[2]"] + IMP) == 9
    assert uc.run_damage_column(BASE + IMP) == 8      # no precut fix: damage/atom is the run damage
