"""pericrack.run.engines: the cases of a deck sweep and of the Kalthoff-Winkler driver handed to a
local dask.distributed cluster of 2 workers give the results that this machine's processes give,
resume as they do, and use both workers."""
import json

import pytest

from pericrack.run import engines, sweep
from pericrack.run import worker as kw_worker

import test_sweep

distributed = pytest.importorskip("distributed", reason="dask.distributed (Debian python3-distributed) is missing")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as lc, distributed.Client(lc) as client:
        yield client


def quiet(*_):
    pass


def test_a_deck_sweep_on_two_workers_equals_the_local_one_and_resumes(cluster, tmp_path):
    for d in ("local", "dask"):
        (tmp_path / d).mkdir()
    local = test_sweep.make(tmp_path / "local")
    assert set(local.run(echo=quiet, poll=0.05).values()) == {"ran"}
    far = test_sweep.make(tmp_path / "dask", jobs=None)
    eng = engines.Dask(client=cluster)
    assert eng.slots(None) == 2
    log = []
    with distributed.get_task_stream(cluster) as ts:
        states = far.run(echo=log.append, poll=0.05, engine=eng)
    assert set(states.values()) == {"ran"} and len(states) == 8
    assert any("8 to run, 2 side by side on engine dask" in l for l in log), log
    assert len({t["worker"] for t in ts.data}) == 2          # both workers ran cases
    for a, b in zip(local.rows(), far.rows()):
        assert a == b                                      # the same outputs, case for case
    # resumed: every case finished, nothing handed to the engine (counted at the engine: the
    # scheduler's task stream may still deliver the first run's last records, clock-corrected)
    submitted = []
    start = eng.start
    eng.start = lambda case, *a, **k: submitted.append(case.name) or start(case, *a, **k)
    again = far.run(echo=quiet, poll=0.05, engine=eng)
    assert set(again.values()) == {"done"} and submitted == []


def test_the_kalthoff_winkler_driver_on_the_cluster(cluster, tmp_path, plugin):
    kw = dict(dx=0.004, np_=1, nsample=6, pair="peri/pmb/fast", echo=quiet, poll=0.2)
    kw_worker.run_cases(["reference", "density_1.00_s1"], results=tmp_path / "local", **kw)
    states = kw_worker.run_cases(["reference", "density_1.00_s1"], results=tmp_path / "dask",
                                 engine=engines.Dask(client=cluster), **kw)
    assert states == {"reference": "ran", "density_1.00_s1": "ran"}
    for n in states:
        a, b = (json.loads((tmp_path / d / n / "result.json").read_text()) for d in ("local", "dask"))
        assert a["status"] == b["status"] == "ok"
        assert a["series"] == b["series"] and a["metrics"] == b["metrics"]
    again = kw_worker.run_cases(["reference"], results=tmp_path / "dask", engine=engines.Dask(client=cluster), **kw)
    assert again == {"reference": "done"}


def test_a_case_whose_task_fails_is_recorded_as_failed(cluster, tmp_path):
    c = sweep.Case("gone", tmp_path / "gone", {"x": 1}, ["/nonexistent/command"], lock=False)
    states = sweep.run_cases([c], echo=quiet, poll=0.05, engine=engines.Dask(client=cluster))
    assert states == {"gone": "failed"}
    res = json.loads((tmp_path / "gone" / "result.json").read_text())
    assert res["status"] == "failed" and res["returncode"] == engines.TASK_FAILED
    assert "engine dask: the task failed: FileNotFoundError" in res["output_tail"]


def test_engine_names_are_checked():
    assert engines.from_spec(None).name == engines.from_spec("local").name == "local"
    for bad in ("slurm", "dask:", "dask"):
        with pytest.raises(ValueError, match="local or dask:ADDRESS"):
            engines.from_spec(bad)
    with pytest.raises(RuntimeError, match="engine dask: no scheduler at tcp://127.0.0.1:9"):
        engines.Dask("tcp://127.0.0.1:9", timeout="2s")


def test_the_default_layout_runs_serial_cases_side_by_side_where_a_batch_fills_the_cores(monkeypatch):
    """bench/bench_throughput.py: two serial cases side by side make more runs per hour than one
    case on both cores, so that is the default layout for a batch of at least as many cases as
    cores; a smaller batch gets all the cores; --np (np_) overrides; a cluster gets serial cases."""
    from pericrack.run import worker
    monkeypatch.setattr(worker.os, "cpu_count", lambda: 2)
    assert worker.layout(5) == (1, 2) and worker.layout(2) == (1, 2)
    assert worker.layout(1) == (2, 1)
    assert worker.layout(5, np_=2) == (2, None) and worker.layout(5, np_=2, jobs=1) == (2, 1)
    assert worker.layout(5, engine="dask:tcp://x:1") == (1, None)
