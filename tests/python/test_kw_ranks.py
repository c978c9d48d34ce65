"""The Kalthoff-Winkler deck at 4 mm, notch cut and random micro-cracks (two peri/precut fixes,
crack/tip with damage joined), on 1, 2 and 4 ranks: the same tip series, member counts included."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
KW = ROOT / "examples" / "kalthoff-winkler"


@pytest.mark.parametrize("pair", ["peri/pmb", "peri/pmb/fast"])
def test_same_tips_on_1_2_4_ranks(plugin, tmp_path, pair):
    tips = []
    for n in (1, 2, 4):
        out = tmp_path / f"np{n}"
        out.mkdir()
        cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(n), "lmp", "-in", str(KW / "kw.in"),
               "-var", "dx", "0.004", "-var", "mc", "random", "-var", "seed", "3", "-var", "pair", pair,
               "-var", "kwdir", str(KW), "-var", "plugin", plugin, "-var", "out", str(out),
               "-log", str(out / "log"), "-screen", "none", "-nocite"]
        subprocess.run(cmd, check=True, timeout=300, env=dict(os.environ, OMP_NUM_THREADS="1"))
        lines = (out / "tips.txt").read_text().splitlines()
        names = [l for l in lines if l.startswith("#")][-1][1:].split()
        tips.append([l for l in lines if not l.startswith("#")])
    assert len(tips[0]) == 28
    # a crack grew in both halves: member counts well above zero at the end
    last = dict(zip(names, map(float, tips[0][-1].split())))
    assert last["c_tipL[7]"] > 10 and last["c_tipR[7]"] > 10
    assert tips[0] == tips[1] == tips[2]
