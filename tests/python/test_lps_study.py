"""pericrack.studies.lps: the comparison table of the Kalthoff-Winkler reference under peri/lps
beside the PMB reference, from the archived runs."""
import shutil

from pericrack.studies import lps


def test_the_table_sets_each_finished_lps_run_beside_pmb_and_the_paper(tmp_path):
    # a stand-in LPS run at nu = 0.3: the archived PMB reference itself, so every difference is 0
    src = lps.PMB
    dst = tmp_path / "nu0.3" / "reference"
    dst.mkdir(parents=True)
    for f in ("result.json", "path.txt", "budget.txt", "log.lammps", "tips.txt"):
        shutil.copy(src / f, dst / f)
    rs = lps.rows(tmp_path)
    assert [label for label, _ in rs] == ["PMB (peri/pmb/fast)", "LPS nu = 0.3 (peri/lps)"]
    text = lps.table(rs)
    lines = text.splitlines()
    assert lines[2].startswith("| PMB (peri/pmb/fast) | 8.7e-08 |") and "| 30.45 | 91.35 |" in lines[2]
    assert lines[4].startswith("| paper (PMB) |") and "| 1345 | 1345 |" in lines[4]
    assert "LPS nu = 0.3 (peri/lps) against PMB: initiation +0.00 us, edge +0.00 us" in text
    assert "init-edge speed +0.0 %" in text
    # without LPS runs: PMB and the paper only
    assert len(lps.table(lps.rows(tmp_path / "none")).splitlines()) == 5


def test_the_figure_needs_an_lps_damage_map(tmp_path):
    # no LPS run in the folder: nothing drawn, nothing written
    assert lps.figure(tmp_path / "fig.png", tmp_path / "none") is None
    assert not (tmp_path / "fig.png").exists()
