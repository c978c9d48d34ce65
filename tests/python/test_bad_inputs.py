"""tests/python/bad_inputs.py: every bad input of the list gets what it must (an error, or at least a
warning: never silent acceptance of garbage), the controls run, and nothing crashes or hangs."""
import time

import bad_inputs


def test_no_bad_input_is_accepted_silently(plugin):
    cases = bad_inputs.cases()
    assert len(cases) >= 130
    styles = {c.style for c in cases}
    assert styles == {"fix peri/precut", "fix peri/impactor", "compute crack/tip", "fix peri/timestep",
                      "pair_style peri/pmb/fast", "fix peri/energy"}
    assert sum(c.must == "right" for c in cases) >= 7    # silent wrong results, checked against twins
    t0 = time.monotonic()
    results = bad_inputs.run_cases(cases, plugin, timeout=20.0)
    problems = [f"{c.style}: {c.name}: {bad_inputs.problem(c, r)}" for c, r in zip(cases, results)
                if bad_inputs.problem(c, r)]
    assert not problems, "\n".join(problems)
    assert time.monotonic() - t0 < 60.0


def test_the_runner_reports_a_hang_and_a_crash(plugin):
    """The per-case limit and a worker killed by a signal are caught; the next case still runs."""
    def py(code):    # LAMMPS' python command runs the code (at once) in the worker's interpreter
        return f'python now here "{code}"\n'
    deck = bad_inputs.body()
    cases = [bad_inputs.Case("any", "hang", "", deck + py("import time; time.sleep(30)"), "accept", None),
             bad_inputs.Case("any", "crash", "", deck + py("import os; os.kill(os.getpid(), 9)"), "accept", None),
             bad_inputs.Case("any", "fine", "", deck + "run 0\n", "accept", None)]
    # a case's limit well above a worker's start under load (3 s was too little at load 8), below the hang
    results = bad_inputs.run_cases(cases, plugin, timeout=10.0)
    assert [r["outcome"] for r in results] == ["HANG", "CRASH", "ACCEPTED"]
    assert all(bad_inputs.problem(c, r) for c, r in zip(cases[:2], results[:2]))


def test_out_of_range_number_by_host(fails, plugin):
    """1e400 overflows a double: 29Sep2021 reads it as inf and the style rejects the value;
    4Feb2025 and 4Jul2026 stop at the number themselves, naming it."""
    from conftest import host_date
    from peri_setup import block
    msg = fails(block(6, 4, 3, plugin=plugin) + "fix dtc all peri/timestep set 1e400\nrun 0\n")
    if host_date() < 20250204:
        assert "Fix peri/timestep set must be a positive fraction" in msg
    else:
        assert "Floating point number 1e400 in input script or data file is out of range" in msg
