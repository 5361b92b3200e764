"""Where many independent tasks run (simulation runs, rendered frames): one after the other in
this process, in a pool of local processes, or on a Dask cluster (`docs/cluster.md`).

Every executor has the same small interface: `with executor:` starts (or connects to) its
workers, `check_shared(folder)` makes sure every worker sees the folder the tasks write into,
and `run(tasks)` waits for all of them and returns one `Outcome` each, a failure included, so
that one failed task does not lose the others. A task is a picklable top-level function with
its arguments; it must be safe to run again (Dask reruns the task of a worker that died).

Numba threads: a task in a pool of `jobs` processes gets `cores // jobs` threads; on Dask, a
task gets its host's cores divided by the Dask threads of all workers on that host.

numba and dask (an optional dependency) are imported inside the functions that use them: the
CLI and a local executor start without them.
"""

from __future__ import annotations

import multiprocessing
import os
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .progress import progress_bar

PROBE_FILE = ".kazakami-probe"
RETRIES = 2  # Dask reruns a task that raised this many times (a worker's death is separate)
CONNECT_TIMEOUT = 20  # seconds to reach a scheduler
SHARED_STORAGE = ("the run folders must be on storage every worker sees, under the same path "
                  "(a shared file system; docs/cluster.md)")


class ExecutorError(Exception):
    """An executor that cannot be used as asked: no dask, no scheduler at the address, or a
    folder that some worker cannot see. The message names the flag or the folder."""


class Interrupted(Exception):
    """Ctrl-C while tasks were running (runs under way wrote a checkpoint where they could)."""


@dataclass(frozen=True)
class Task:
    label: str  # names the task in progress bars and failures
    fn: Callable
    args: tuple
    weight: float = 0.0  # heavier tasks start first


@dataclass
class Outcome:
    label: str
    result: Any = None
    error: str | None = None  # "TypeName: message" when the task failed
    where: str | None = None  # the Dask worker that ran it


def _failure(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _with_threads(threads: int, fn, *args):
    import numba

    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    return fn(*args)


class Executor:
    """Runs tasks one after the other in this process; a task shows its own progress."""

    spawns_processes = False  # tasks run in other processes: warm numba's cache first

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        pass

    def check_shared(self, folder: Path) -> None:
        """Raise `ExecutorError` unless every worker sees `folder` (here: trivially)."""

    def run(self, tasks: Sequence[Task], *, desc: str = "tasks",
            progress: bool = True) -> list[Outcome]:
        outcomes = []
        for task in tasks:
            try:
                outcomes.append(Outcome(task.label, task.fn(*task.args)))
            except KeyboardInterrupt:
                raise Interrupted(task.label) from None
            except Exception as exc:
                outcomes.append(Outcome(task.label, error=_failure(exc)))
        return outcomes


def run_frames(executor: Executor, tasks: Sequence[Task], folder: Path, desc: str,
               progress: bool) -> list[str]:
    """Run `tasks` (one per frame) on `executor`, whose workers must see `folder`; a Ctrl-C
    there becomes `KeyboardInterrupt` here. Returns `"label: error"` for each failed task."""
    with executor:
        executor.check_shared(folder)
        try:
            outcomes = executor.run(tasks, desc=desc, progress=progress)
        except Interrupted:
            raise KeyboardInterrupt from None
    return [f"{o.label}: {o.error}" for o in outcomes if o.error]


def _heaviest_first(tasks: Sequence[Task]) -> list[Task]:
    return sorted(tasks, key=lambda t: -t.weight)


class LocalPool(Executor):
    """`jobs` spawned processes on this machine, `cores // jobs` numba threads each."""

    spawns_processes = True

    def __init__(self, jobs: int):
        if jobs < 1:
            raise ExecutorError(f"--jobs: expected a whole number >= 1, got {jobs}")
        self.jobs = jobs
        self.threads = max(1, (os.cpu_count() or 1) // jobs)

    def run(self, tasks, *, desc="tasks", progress=True):
        tasks = _heaviest_first(tasks)
        pool = ProcessPoolExecutor(max_workers=self.jobs,
                                   mp_context=multiprocessing.get_context("spawn"))
        bar = progress_bar(total=len(tasks), unit="task", desc=desc, disable=not progress)
        outcomes = []
        try:
            futures = {pool.submit(_with_threads, self.threads, t.fn, *t.args): t.label
                       for t in tasks}
            for fut in as_completed(futures):
                label = futures[fut]
                try:  # a KeyboardInterrupt of the task (Ctrl-C) goes on to the outer except
                    outcomes.append(Outcome(label, fut.result()))
                except Exception as exc:
                    outcomes.append(Outcome(label, error=_failure(exc)))
                bar.set_postfix_str(label, refresh=False)
                bar.update(1)
        except KeyboardInterrupt:
            raise Interrupted(desc) from None
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            bar.close()
        return outcomes


# ----------------------------------------------------------------------------- Dask
def _require_distributed(flag: str):
    try:
        import distributed
    except ImportError:
        raise ExecutorError(f"{flag} needs dask.distributed, an optional extra: "
                            "pip install 'kazakami[dask]'") from None
    return distributed


def _sees(path: str, token: str) -> bool:
    try:
        return Path(path).read_text() == token
    except OSError:
        return False


def _on_worker(probe: tuple[str, str] | None, host_threads: dict, fn, *args):
    """A task on a Dask worker: check the shared folder, set numba's threads, run."""
    from dask.system import CPU_COUNT
    from distributed import get_worker
    from distributed.comm import get_address_host

    worker = get_worker()
    where = worker.address if worker.name is None else str(worker.name)
    if probe is not None and not _sees(*probe):
        raise ExecutorError(f"worker {where} cannot see {Path(probe[0]).parent}: "
                            + SHARED_STORAGE)
    sharing = host_threads.get(get_address_host(worker.address), worker.state.nthreads)
    return _with_threads(CPU_COUNT // max(1, sharing), fn, *args), where


class DaskCluster(Executor):
    """Tasks on a `dask.distributed` cluster: an existing scheduler at `address`, or a
    `LocalCluster` of `workers` processes (one task at a time each) started here."""

    spawns_processes = True

    def __init__(self, address: str | None = None, workers: int | None = None):
        if (address is None) == (workers is None):
            raise ValueError("give a scheduler address or a number of workers")
        self.flag = f"--scheduler {address}" if address else f"--dask {workers}"
        if workers is not None and workers < 1:
            raise ExecutorError(f"--dask: expected a whole number >= 1, got {workers}")
        _require_distributed(self.flag.split()[0])
        self.address, self.workers = address, workers
        self.client = self.cluster = None
        self.probe: tuple[str, str] | None = None

    def __enter__(self):
        from distributed import Client, LocalCluster

        try:
            if self.address:
                self.client = Client(self.address, timeout=CONNECT_TIMEOUT)
            else:
                self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                            processes=True, host="127.0.0.1",
                                            dashboard_address=":0")  # a free port
                self.client = Client(self.cluster)
        except (OSError, TimeoutError) as exc:
            self.close()
            raise ExecutorError(f"{self.flag}: cannot reach the scheduler: {exc}") from None
        return self

    def _remove_probe(self) -> None:
        if self.probe is not None:
            Path(self.probe[0]).unlink(missing_ok=True)
            self.probe = None

    def close(self) -> None:
        self._remove_probe()
        for part in (self.client, self.cluster):
            if part is not None:
                part.close()
        self.client = self.cluster = None

    def _workers(self) -> dict:
        try:
            return self.client.scheduler_info(n_workers=-1)["workers"]  # some list only 5
        except TypeError:  # older distributed: always all of them
            return self.client.scheduler_info()["workers"]

    def check_shared(self, folder: Path) -> None:
        """Write a token into `folder` and have every worker read it back. Workers that join
        later are checked by each task before it runs."""
        path = Path(folder).absolute() / PROBE_FILE
        token = uuid.uuid4().hex
        path.write_text(token)
        self.probe = (str(path), token)
        seen = self.client.run(_sees, *self.probe, on_error="return")
        info = self._workers()
        blind = [f"{address} ({info.get(address, {}).get('name', '?')})"
                 for address, ok in seen.items() if ok is not True]
        if blind:
            self._remove_probe()
            raise ExecutorError(f"{self.flag}: worker {', '.join(blind)} cannot see {folder}: "
                                + SHARED_STORAGE)

    def run(self, tasks, *, desc="tasks", progress=True):
        from distributed import as_completed as completed

        host_threads: dict[str, int] = {}  # Dask threads on each host share its cores
        for w in self._workers().values():
            host_threads[w["host"]] = host_threads.get(w["host"], 0) + w["nthreads"]
        batch = uuid.uuid4().hex[:8]
        tasks = _heaviest_first(tasks)
        bar = progress_bar(total=len(tasks), unit="task", desc=desc, disable=not progress)
        futures = {}
        outcomes = []
        try:
            for i, t in enumerate(tasks):
                fut = self.client.submit(_on_worker, self.probe, host_threads, t.fn, *t.args,
                                         key=f"kazakami-{desc}-{t.label}-{batch}",
                                         retries=RETRIES, priority=len(tasks) - i)
                futures[fut] = t.label
            for fut in completed(futures):
                label = futures[fut]
                try:
                    result, where = fut.result()
                    outcomes.append(Outcome(label, result, where=where))
                except Exception as exc:
                    outcomes.append(Outcome(label, error=_failure(exc)))
                bar.set_postfix_str(label, refresh=False)
                bar.update(1)
        except KeyboardInterrupt:
            self.client.cancel(list(futures), force=True)
            raise Interrupted(desc) from None
        finally:
            bar.close()
        return outcomes


# ----------------------------------------------------------------------------- command line
def add_executor_args(parser, jobs: bool = True) -> None:
    """`--jobs N` (with `jobs`), `--scheduler ADDRESS`, `--dask N`: one of them."""
    group = parser.add_mutually_exclusive_group()
    if jobs:
        group.add_argument("--jobs", type=int, default=1, metavar="N",
                           help="runs in N local processes (numba threads split among them)")
    group.add_argument("--scheduler", metavar="ADDRESS",
                       help="run each task on the Dask cluster of this scheduler, e.g. "
                            "tcp://10.0.0.5:8786 (pip install 'kazakami[dask]'; the output "
                            "folder must be on storage every worker sees: docs/cluster.md)")
    group.add_argument("--dask", type=int, metavar="N",
                       help="start a local Dask cluster of N worker processes for the tasks")


def executor_from_args(args) -> Executor:
    """The executor the flags of `add_executor_args` ask for; `ExecutorError` on bad ones."""
    if args.scheduler:
        return DaskCluster(address=args.scheduler)
    if args.dask is not None:
        return DaskCluster(workers=args.dask)
    jobs = getattr(args, "jobs", 1)
    return LocalPool(jobs) if jobs != 1 else Executor()
