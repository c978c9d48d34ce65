"""study precision's report on made-up results of known differences: it compares the chosen
precision (mixed or single) with double, metric by metric, damage and momentum, run by run."""
import json

import pytest

from pericrack.studies import precision

METRIC_KEYS = [k for k, _ in precision.METRICS]


def _write_case(folder, metrics, vy, damage, x_shift):
    """result.json (metrics of the right crack, momentum series) and the 91.35 us dump."""
    folder.mkdir(parents=True)
    # the plate takes what the impactor loses: plate plus impactor keep their momentum exactly
    series = {"body_py": [-precision.MIMP * (v - vy[0]) for v in vy], "imp_vy": vy}
    (folder / "result.json").write_text(json.dumps({"metrics": {"R": metrics}, "series": series, "wall_s": 10.0}))
    rows = [f"{i} 1 {0.001 * i + x_shift} 0 0 1.0 2.0 0 {d}" for i, d in enumerate(damage, start=1)]
    (folder / "dump.1050.lammpstrj").write_text(
        "ITEM: TIME\n9.135e-05\nITEM: TIMESTEP\n1050\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ss ss ss\n0 1\n0 1\n0 1\n"
        "ITEM: ATOMS id type x y z vx vy vz c_dmg\n" % len(rows) + "\n".join(rows) + "\n")


@pytest.mark.parametrize("other", ["mixed", "single"])
def test_report_compares_the_chosen_precision_with_double(tmp_path, capsys, other):
    seeds = [1, 2]
    base = {k: 10.0 for k in METRIC_KEYS}
    for prec, bump, dmg in (("double", 0.0, [0.5, 0.25]), (other, 1.5, [0.5, 0.75])):
        for n, off in (("reference", 0.0), ("density_1.00_s1", 1.0), ("density_1.00_s2", 3.0)):
            m = {k: v + off + bump for k, v in base.items()}
            _write_case(tmp_path / prec / n, m, [-32.0, -20.0], dmg, 1e-4 if prec != "double" else 0.0)
    precision.main(["report", "--precision", other, "--results", str(tmp_path), "--seeds", "1", "2"])
    out = capsys.readouterr().out
    assert f"reference {other}" in out and f"seeds: {other} - double" in out
    # every metric: the other precision is 1.5 above double on each seed
    for _, label in precision.METRICS:
        row = next(l for l in out.splitlines() if l.startswith(f"| {label} |"))
        assert row.rstrip().endswith("| +1.5 (+1.5) |"), row
    # damage 0.75 against 1.00 per run, positions 1e-4 apart, momentum conserved exactly
    run_row = next(l for l in out.splitlines() if l.startswith("| density_1.00_s1 |"))
    assert "0.00e+00 | 0.00e+00 | 0.75 / 1.25 | 0.0001 |" in run_row
    assert "double - double" not in out and f"{other} - double +0.5 (largest +0.5)" in out
