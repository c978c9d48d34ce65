"""tools/ as a library (issue 14): the Kalthoff-Winkler driver is a command line over four modules,
the cases (kw_cases), the worker that drives LAMMPS (kw_worker), the metrics of a result
(kw_results) and the tables and figures (kw_report). Each name has one owner; the parts that do
not drive LAMMPS import without it; a report is made from a results folder by the library alone."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
from pericrack import cli as drv
from pericrack.analysis import results as kw_results
from pericrack.cases import kw as kw_cases
from pericrack.output import report as kw_report
from pericrack.run import worker as kw_worker

from test_crack_metrics import HORIZON, PT, SEED, SIDE, _paper_tips

PARTS = (kw_cases, kw_results, kw_worker, kw_report)


def test_the_library_imports_without_lammps_or_mpi():
    # a blocker makes `import lammps` and `import mpi4py` fail: nothing at import time needs them
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] in ('lammps', 'mpi4py'):\n"
            "            raise ImportError('blocked: ' + name)\n"
            "sys.meta_path.insert(0, Block())\n"
            "import pericrack.cases.kw, pericrack.analysis.results, pericrack.run.worker, pericrack.output.report, pericrack.cli\n"
            "print('imported', 'lammps' in sys.modules)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["imported", "False"]


def test_each_name_has_one_owner():
    defined = {}
    for m in PARTS:
        for name, obj in vars(m).items():
            if callable(obj) and getattr(obj, "__module__", None) == m.__name__:
                assert name not in defined, f"{name} defined in {defined.get(name)} and {m.__name__}"
                defined[name] = m.__name__
    # the driver defines only its command line and re-exports the owners' objects themselves
    own = [n for n, o in vars(drv).items() if callable(o) and getattr(o, "__module__", None) == drv.__name__]
    assert own == ["main"]
    for name in drv.__all__:
        owners = [m for m in PARTS if name in vars(m) and vars(m)[name] is getattr(drv, name)]
        assert owners, name


def _synthetic_result(folder):
    """A finished reference case whose right crack runs straight from the seed, 75 mm by 91.35 us
    (test_crack_metrics' paper-like tips), the left crack its mirror image."""
    tx, ty = _paper_tips()
    series = {"time": list(PT), "imp_vy": [-20.0] * len(PT)}
    for side, sx in (("R", 1.0), ("L", -1.0)):
        x = sx * np.asarray(tx)
        for f, v in (("tx", x), ("ty", ty), ("length", np.hypot(x - sx * SEED[0], np.asarray(ty) - SEED[1])),
                     ("speed", np.zeros(len(PT))), ("tinit", np.full(len(PT), -1.0)),
                     ("tedge", np.full(len(PT), -1.0))):
            series[f"{side}_{f}"] = [float(a) for a in v]
    params = kw_cases.case_params("reference", 0.001, nsample=27, pair="peri/pmb/fast")
    result = {"status": "ok", "params": params, "seeds": {"R": list(SEED), "L": [-SEED[0], SEED[1]]},
              "horizon": HORIZON, "plate_x": list(SIDE), "series": series}
    d = kw_cases.case_dir(folder, "reference")
    d.mkdir(parents=True)
    (d / "result.json").write_text(json.dumps(result))
    return result


def test_a_report_from_a_results_folder(tmp_path):
    _synthetic_result(tmp_path)
    res = kw_results.load_results(["reference"], tmp_path)["reference"]
    # 75 mm between initiation (30.45 us) and the edge (91.35 us): 1232 m/s, both cracks alike
    for side in "LR":
        m = res["metrics"][side]
        assert m["pd_initiation_us"] == pytest.approx(30.45) and m["pd_edge_us"] == pytest.approx(91.35)
        assert m["pd_avg_speed"] == pytest.approx(0.075 / 60.9e-6)
    assert res["path_metrics"] is None          # no path.txt: the path columns are left out
    csv_p, md_p = kw_report.write_tables("lib", ["reference"], tmp_path, tmp_path / "out")
    md = md_p.read_text()
    # 43 mm between the samples at 52.2 and 91.35 us: 1098 m/s in the paper's window
    for side in "LR":
        assert f"| reference | {side} | 1 | 30.45 (30.5) | 91.35 (91.4) | 1232 (1345) | 1098 (1345) |" in md
    assert "Crack path" not in md
    # the one table the command line prints: the paper's definitions against the paper; no path.txt,
    # so no continuous speed; one run is one run of two cracks
    table = kw_report.main_table(["reference"], tmp_path)
    head, sep, *rows = table.split("\n\n")[0].splitlines()
    assert head.startswith("| case | crack | runs | initiation [us] | edge [us] | speed initiation-edge [m/s] |")
    assert "continuous speed 52.2-91.4 us [m/s]" in head and "tip speed" not in table
    assert rows[:2] == [f"| reference | {c} | 1 run, 1 crack | 30.45 (30.5) | 91.35 (91.4) | 1232 (1345) | 1098 (1345) | - |"
                        for c in "LR"]
    # both: the mean and the spread of the two cracks (alike here)
    assert rows[2] == ("| reference | both | 1 run, 2 cracks | 30.45 ± 0.00 (30.5) | 91.35 ± 0.00 (91.4) | 1232 ± 0 (1345) "
                       "| 1098 ± 0 (1345) | - |")
    legend = table.split("\n\n")[1]
    assert legend.count("\n") == 1 and "initiation = first sample beyond one horizon" in legend


def test_the_worker_command_runs_the_worker_module():
    cmd = kw_worker._worker_cmd(1, {"case": "x"}, pathlib.Path("/tmp/x"))
    assert cmd[:4] == [sys.executable, "-m", "pericrack.run.worker", "_worker"]
    p = subprocess.run(cmd[:3], capture_output=True, text=True)
    assert p.returncode != 0 and "usage: python3 -m pericrack.run.worker _worker PARAMS_JSON FOLDER" in p.stderr
