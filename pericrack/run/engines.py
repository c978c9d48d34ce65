"""Where pericrack.run.sweep.run_cases starts its cases: processes on this machine (`local`, the
default) or the workers of a dask.distributed cluster (`dask:ADDRESS`, Debian's
python3-distributed). Either way the runner decides what runs (the resume and build checks,
the folders, result.json); the engine only starts each case's command and reports its exit status.

    --engine local                      # this machine, --jobs cases side by side
    --engine dask:tcp://HOST:8786       # a running scheduler; each case is one task

A dask cluster for pericrack (shell commands; every node sees the results folder and the checkout
at the same paths, with the host LAMMPS and plugin built, as on a shared file system):

    dask-scheduler --port 8786 &
    dask-worker tcp://HOST:8786 --nthreads 1 --nworkers 1      # on each node, once per case it may hold

A task runs the case's command (e.g. `mpirun -np 2 python3 -m pericrack.run.worker _worker ...`) in
its folder with the runner's environment, so one case stays one LAMMPS MPI run on one node; a
worker with one thread holds one case at a time (give each node as many workers as it has cores
for its cases' ranks). --jobs is how many cases are in flight at once (default: the cluster's
worker threads). The case's worker takes its folder's lock itself on the node that runs it.
A runner stopped by Ctrl-C cancels the tasks not started; tasks already running finish (their
worker writes result.json); the next run of the runner sees them as finished, or as partial.
"""
import subprocess

TASK_FAILED = 125   # the exit status given to a case whose dask task raised (not its command)


def run_command(argv, env, cwd, out):
    """Run argv in cwd with env, stdout and stderr into the file out; its exit status."""
    with open(out, "w") as fh:
        return subprocess.run(argv, stdout=fh, stderr=subprocess.STDOUT, env=env, cwd=cwd).returncode


class Local:
    """Processes of this machine; a process dies with the runner (die_with_parent)."""
    name = "local"

    def slots(self, jobs):
        return max(1, int(jobs or 1))

    def start(self, case, lock, preexec=None):
        fh = open(case.folder / case.out, "w")
        proc = subprocess.Popen(case.argv, stdout=fh, stderr=subprocess.STDOUT, env=case.env, cwd=case.folder,
                                preexec_fn=preexec, pass_fds=(lock.fileno(),) if lock else ())
        return proc, fh

    def poll(self, handle, out=None):
        """The exit status, or None while it runs."""
        proc, fh = handle
        rc = proc.poll()
        if rc is not None:
            fh.close()
        return rc

    def close(self):
        pass


class Dask:
    """The workers of a dask.distributed scheduler at address (or a given Client)."""
    name = "dask"

    def __init__(self, address=None, client=None, timeout="20s"):
        if client is None:
            try:
                from distributed import Client
            except ImportError as e:
                raise RuntimeError("engine dask needs dask.distributed (Debian: apt install python3-distributed)") from e
            try:
                client = Client(address, timeout=timeout)
            except (OSError, TimeoutError) as e:
                raise RuntimeError(f"engine dask: no scheduler at {address} ({e})") from e
            self._own = True
        else:
            self._own = False
        self.client = client

    def slots(self, jobs):
        if jobs:
            return max(1, int(jobs))
        return max(1, sum(self.client.nthreads().values()))

    def start(self, case, lock, preexec=None):
        # a lock the runner took (Case lock=True) stays with the runner while the task runs
        return self.client.submit(run_command, case.argv, case.env, str(case.folder), str(case.folder / case.out),
                                  pure=False, key=f"pericrack-{case.name}-{case.folder}")

    def poll(self, fut, out=None):
        """The exit status, or None while it runs; a task that raised (a lost worker, a missing
        folder on the node) gets TASK_FAILED, and its error is appended to the file out."""
        if not fut.done():
            return None
        try:
            return int(fut.result())
        except Exception as e:             # noqa: BLE001 (whatever the task raised is reported)
            if out is not None:
                with open(out, "a") as fh:
                    fh.write(f"\nengine dask: the task failed: {type(e).__name__}: {e}\n")
            return TASK_FAILED

    def close(self):
        if self._own:
            self.client.close()


def from_spec(spec):
    """The engine a --engine value names: None or 'local', or 'dask:ADDRESS'; ValueError otherwise."""
    spec = spec or "local"
    if spec == "local":
        return Local()
    if spec.startswith("dask:") and len(spec) > 5:
        return Dask(spec[5:])
    raise ValueError(f"engine {spec!r}: local or dask:ADDRESS (e.g. dask:tcp://127.0.0.1:8786)")
