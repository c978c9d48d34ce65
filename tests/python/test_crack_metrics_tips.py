"""pericrack.analysis.metrics reads the Kalthoff-Winkler deck's tips.txt without column flags: both
crack/tip computes (tipL, tipR), the project initiation the compute's own (value 8), not the first
sample with any length (issue 19: 'no length column', and 34.8 us where the compute said 47.8)."""
import json
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from conftest import PERICRACK

TOOL = [*PERICRACK, "metrics"]
T = [4.35e-6 * k for k in range(28)]


def tips_file(path):
    """The columns of the deck's fix tips (kw.in: v_t c_tipL[1*9] c_tipR[1*9] f_imp[2] f_imp[5]
    f_imp[8]); the right crack runs 1 mm per sample from 30.45 us, its length exceeding the
    horizon (the compute's initiation, value 8) at 47.85 us; the left one never starts."""
    names = ["TimeStep", "v_t"] + [f"c_tip{s}[{k}]" for s in "LR" for k in range(1, 10)] + \
        ["f_imp[2]", "f_imp[5]", "f_imp[8]"]
    lines = ["# Time-averaged data for fix tips", "# " + " ".join(names)]
    for k, t in enumerate(T):
        lr = max(0, k - 6) * 1e-3                            # > 0 from sample 7 (30.45 us)
        tinit = 47.85e-6 if t >= 47.85e-6 - 1e-12 else -1    # length above the horizon
        left = [-0.0255, 0.0495, 0.004, 0, 0, 0, 0, -1, -1]
        right = [0.0255 + lr, 0.0495, 0.004, lr, lr, 230.0 if lr else 0, 1, tinit, -1]
        lines.append(" ".join(repr(v) for v in [50 * k, t] + left + right + [0.15, -32.0, 0.0]))
    path.write_text("\n".join(lines) + "\n")


def test_tips_file_without_flags(tmp_path):
    tips_file(tmp_path / "tips.txt")
    proc = subprocess.run([*TOOL, str(tmp_path / "tips.txt"), "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    r = json.loads(proc.stdout)
    assert set(r) == {"tipL", "tipR"}
    assert r["tipR"]["initiation_time"] == pytest.approx(47.85e-6)      # the compute's, not 30.45 us
    assert r["tipL"]["initiation_time"] is None
    txt = subprocess.run([*TOOL, str(tmp_path / "tips.txt")], capture_output=True, text=True)
    assert txt.returncode == 0 and "== compute tipL" in txt.stdout and "== compute tipR" in txt.stdout
    # one compute by name, and a threshold given: the threshold decides
    one = subprocess.run([*TOOL, str(tmp_path / "tips.txt"), "--tip", "tipR", "--json",
                          "--init-length", "0"], capture_output=True, text=True)
    assert one.returncode == 0 and json.loads(one.stdout)["initiation_time"] == pytest.approx(30.45e-6)
    # a compute the file does not have: the message names the ones it has
    bad = subprocess.run([*TOOL, str(tmp_path / "tips.txt"), "--tip", "tipX"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "compute(s) tipL, tipR: give --tip ID" in bad.stderr
    assert "Traceback" not in bad.stderr
