"""Batches of episodes: run a list of jobs on one engine, in job order, with a progress line.

Engines: `local` (the default) starts Ray on this machine (`ray.init()`, `workers` CPUs), or the fork
pool where Ray is not installed (it says so once); `pool` is the fork pool; `address=ADDR` runs on a
Ray cluster (`ray start --head` prints the address). One job is one Ray task. A Ray worker is a
fresh process, not a fork of this one: it gets the settings of fn's module as they are here (its
plain module-level values, such as eval.py's PROGRAM and NOISE) and its loaded controllers (a
CController travels as its C source and manifest and is built once a node, loaded once a worker
process: controller._arrive), once per worker process and batch.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import sys
import time
import traceback

ENGINES = ("local", "pool")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# what a cluster's nodes are not sent of the working tree (runtime_env working_dir)
CLUSTER_EXCLUDES = [".venv", "build", "out", ".git", ".pytest_cache", ".hypothesis", "**/__pycache__"]
_said: set = set()


def _say_once(msg: str) -> None:
    if msg not in _said:
        _said.add(msg)
        print(msg, file=sys.stderr)


class EngineError(ValueError):
    """An engine that cannot run here: an unknown name, a cluster that cannot be reached."""


class JobError(Exception):
    """One or more jobs of a batch raised; `failures` holds (job, traceback text) pairs."""

    def __init__(self, failures):
        self.failures = failures
        first = failures[0][1].strip().splitlines()[-1] if failures else ""
        super().__init__(f"{len(failures)} job(s) failed; the first: {first}")


def _guarded(args):
    fn, job = args
    try:
        return True, fn(job)
    except Exception:                       # a job's failure is reported, not a dead pool
        return False, traceback.format_exc()


class Progress:
    """`label: done/total, failures, ETA` on stderr: redrawn in place on a terminal, a line every
    10% otherwise (CI logs)."""

    def __init__(self, total: int, label: str, stream=None):
        self.total, self.label = total, label
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.t0 = time.perf_counter()
        self.done = self.failed = 0
        self._last_pct = -10
        self._last_draw = 0.0
        self.last = ""          # the job that finished last, by name

    def line(self) -> str:
        el = time.perf_counter() - self.t0
        eta = el / self.done * (self.total - self.done) if self.done else float("nan")
        eta_s = "?" if eta != eta else f"{eta:.0f} s"
        return (f"{self.label}: {self.done}/{self.total} runs, {self.failed} failed, "
                f"{el:.0f} s, ETA {eta_s}" + (f" (last done: {self.last})" if self.last else ""))

    def update(self, ok: bool, what: str = "") -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        self.last = what
        now = time.perf_counter()
        if self.tty:
            if now - self._last_draw >= 0.2 or self.done == self.total:
                self._last_draw = now
                self.stream.write("\r" + self.line() + "   ")
                self.stream.flush()
        else:
            pct = self.done * 100 // max(1, self.total)
            if pct >= self._last_pct + 10 or self.done == self.total:
                self._last_pct = pct - pct % 10
                self.stream.write(self.line() + "\n")
                self.stream.flush()

    def close(self) -> None:
        if self.tty and self.done:
            self.stream.write("\n")
            self.stream.flush()


class Steps:
    """`label k/n: what, T s elapsed` on stderr, one line a step as it starts: the stages of a
    benchmark (a line each, on a terminal or in a CI log alike)."""

    def __init__(self, total: int, label: str, stream=None):
        self.total, self.label, self.k = total, label, 0
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()

    def start(self, what: str) -> None:
        self.k += 1
        self.stream.write(f"{self.label} {self.k}/{self.total}: {what}, "
                          f"{time.perf_counter() - self.t0:.0f} s elapsed\n")
        self.stream.flush()


def job_name(job) -> str:
    """A job by its id (or group) and seed, for the progress line: `slope seed 3`."""
    if not isinstance(job, dict):
        return ""
    name = str(job.get("id") or job.get("group") or "")
    if "x" in job and job["x"] is not None:
        name += f" {job['x']}"
    if "seed" in job:
        name += f" seed {job['seed']}"
    return name.strip()


def _plain(v) -> bool:
    if v is None or isinstance(v, (bool, int, float, str)):
        return True
    if isinstance(v, (tuple, list)):
        return all(_plain(x) for x in v)
    if isinstance(v, dict):
        return all(isinstance(k, str) and _plain(x) for k, x in v.items())
    return False


def module_state(fn) -> dict:
    """What a Ray worker needs of fn's module to run as a fork would: its plain module-level values
    and its CController instances (both as they are now, after a main() set them)."""
    name = getattr(fn, "__module__", "")
    mod = sys.modules.get(name, None)
    if mod is None or name == "__main__":
        return {}               # a script's function travels by value, with the globals it uses
    try:
        from .controller import CController
    except ImportError:                 # the harness without its sim extra: no controllers to carry
        CController = ()
    return {k: v for k, v in vars(mod).items()
            if not k.startswith("__") and (_plain(v) or isinstance(v, CController))}


_RAY_AT = None         # the cluster address this process joined (None: a local instance)
_INSTALLED = None      # the batch key whose module state this worker process holds


def _ray_run(fn, key, box, cwd, job):
    """A Ray task: fn's module set as the driver had it (once a process and batch), then fn(job)."""
    global _INSTALLED
    if _INSTALLED != key:
        import ray
        state = ray.get(box[0])
        if state:
            mod = sys.modules[fn.__module__]
            for k, v in state.items():
                setattr(mod, k, v)
        if cwd and os.path.isdir(cwd):
            os.chdir(cwd)               # relative paths in jobs mean the same as in the driver
        _INSTALLED = key
    return _guarded((fn, job))


def ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _reachable(address: str) -> None:
    """A plain HOST:PORT must answer at once: Ray itself retries an absent head for minutes."""
    import socket
    host, sep, port = address.rpartition(":")
    if not sep or "://" in address or not port.isdigit():
        return                          # `auto`, ray://...: Ray's own resolution
    try:
        socket.create_connection((host, int(port)), timeout=5).close()
    except OSError as e:
        raise EngineError(f"cannot join the Ray cluster at {address}: {e.strerror or e} "
                          "(is `ray start --head` running there?)") from None


def ray_start(workers: int, address: str | None = None):
    """Ray, started (or joined) once a process: a local instance of `workers` CPUs, or a cluster."""
    import logging

    global _RAY_AT
    import ray
    if ray.is_initialized():
        if _RAY_AT == (address or None):
            return ray
        ray.shutdown()                  # another cluster than the one this process joined
    _RAY_AT = address or None
    if address:
        _reachable(address)
        # the nodes get this working tree (runtime_c, controllers) beside the installed package
        try:
            ray.init(address=address, logging_level=logging.WARNING,
                     runtime_env={"working_dir": ROOT, "excludes": CLUSTER_EXCLUDES})
        except (ConnectionError, RuntimeError, ValueError) as e:
            _RAY_AT = None
            msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise EngineError(f"cannot join the Ray cluster at {address}: {msg}") from None
    else:
        # address "local": a new instance of this process's own, never one that is running here
        # already (another user's, found through /tmp/ray)
        ray.init(address="local", num_cpus=max(1, workers), include_dashboard=False, logging_level=logging.WARNING,
                 object_store_memory=256 * 1024 * 1024)
    return ray


def engine_for(engine: str, address: str | None) -> str:
    """The engine that will run: `ray` or `pool` (local without Ray is the pool, said once)."""
    if engine not in ENGINES:
        raise EngineError(f"unknown engine `{engine}`; choose from {', '.join(ENGINES)}")
    if address is not None:
        if engine == "pool":
            raise EngineError("engine `pool` runs on this machine only: --address needs Ray (--engine local)")
        if not ray_available():
            raise EngineError("--address needs Ray, which is not installed (pip install -e '.[sim]')")
        return "ray"
    if engine == "local":
        if ray_available():
            return "ray"
        _say_once("engine local: Ray is not installed (pip install -e '.[sim]'); running on a fork pool")
    return "pool"


def run_jobs(fn, jobs, *, workers: int = 1, engine: str = "local", address: str | None = None,
             label: str = "runs", progress: bool = True, keep_going: bool = False) -> list:
    """fn(job) for every job, results in job order. fn must be a module-level function (it is sent to
    the workers by name). A job that raises is counted as failed; at the end JobError lists them,
    or with keep_going its result is None.

    engine "local" runs on Ray on this machine (`workers` CPUs), "pool" on a fork pool of `workers`
    processes; where workers is 1 (and no address is given) the jobs run in this process, in order.
    `address` names a Ray cluster (engine local). Results are the same whichever ran them.
    """
    jobs = list(jobs)
    serial = address is None and (workers <= 1 or len(jobs) <= 1)
    if engine not in ENGINES:
        raise EngineError(f"unknown engine `{engine}`; choose from {', '.join(ENGINES)}")
    which = "serial" if serial else engine_for(engine, address)
    bar = Progress(len(jobs), label) if progress else None
    out, failures = [None] * len(jobs), []

    def take(i, res):
        ok, val = res
        if bar:
            bar.update(ok, job_name(jobs[i]))
        if ok:
            out[i] = val
        else:
            failures.append((i, val))

    if serial:
        for i, j in enumerate(jobs):
            take(i, _guarded((fn, j)))
    elif which == "pool":
        with mp.get_context("fork").Pool(min(workers, len(jobs))) as pool:
            for i, res in enumerate(pool.imap(_guarded, [(fn, j) for j in jobs], chunksize=1)):
                take(i, res)
    else:
        ray = ray_start(workers, address)
        remote = ray.remote(num_cpus=1)(_ray_run)
        key = f"{os.getpid()}-{time.time_ns()}"
        box = [ray.put(module_state(fn))]         # in a list: each task fetches it only when new
        cwd = os.getcwd() if address is None else None
        refs = [remote.remote(fn, key, box, cwd, j) for j in jobs]
        where = {r: i for i, r in enumerate(refs)}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for r in done:
                    try:
                        res = ray.get(r)
                    except Exception:            # the task itself died (a worker killed): a failure
                        res = (False, traceback.format_exc())
                    take(where[r], res)
        except BaseException:
            for r in pending:
                ray.cancel(r, force=True)
            raise
    if bar:
        bar.close()
    if failures and not keep_going:
        raise JobError([(jobs[i], tb) for i, tb in sorted(failures, key=lambda f: f[0])])
    return out
