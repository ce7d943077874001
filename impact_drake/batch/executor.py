"""Runs independent jobs on Dask distributed: the executor of `sweep`,
`faults` and the feasible-speed bisection (`RunBatch`, timed; `RunJobs`).

By default a LocalCluster of `num_workers` worker processes (one thread
each) on this machine; with `scheduler` ("tcp://host:8786") the jobs go to
an existing cluster (`dask scheduler`, `dask worker tcp://host:8786`, each
worker with impact_drake installed). A job is a plain picklable value and
`function` a module-level function: each task builds its Diagram inside the
worker, as pydrake objects do not pickle. Results come back in job order, so
a run is deterministic for its jobs whatever the number of workers.
"""

import concurrent.futures
import logging
import os
import signal
import socket
import sys
import time
import typing

from impact_drake.batch.records import RunInfo
from impact_drake.errors import ImpactDrakeError
from impact_drake.impact import compiled_kernels_available

Job = typing.TypeVar("Job")
Result = typing.TypeVar("Result")


class SchedulerError(ImpactDrakeError):
    """A Dask scheduler address that cannot be reached, or a cluster that stops
    answering or cannot start here; the message names it."""


#: Seconds a scheduler may take to answer its first message (connect and
#: identity): a server that accepts and never answers fails within them.
CONNECT_TIMEOUT = 15.0
#: Seconds an existing cluster (--scheduler) may go without a worker at the
#: start before the run stops with exit 2 naming it.
WORKER_WAIT = 30.0
#: Seconds the cluster may go without finishing a task before the run stops
#: with exit 2 naming the scheduler.
#: A sweep impact takes 1-10 s on these machines, a fault campaign's up to 60.
PROGRESS_DEADLINE = 600.0


def _probe_scheduler(address: str, timeout: float) -> dict:
    """The scheduler's identity, asked over a new connection; SchedulerError
    naming `address` when it does not answer within `timeout` seconds (Dask's
    Client waits forever on a server that accepts and stays silent)."""
    # deferred: distributed takes about 1 s to import, and only a Dask run needs it
    import asyncio
    from distributed.comm import connect

    async def identity():
        comm = await connect(address, timeout=timeout)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        answer = asyncio.run(asyncio.wait_for(identity(), timeout))
    except (asyncio.TimeoutError, TimeoutError):
        raise SchedulerError(f"--scheduler '{address}': no answer within {timeout:g} s "
                             "(not running, or not a Dask scheduler?)") from None
    except (OSError, ValueError, TypeError) as error:  # distributed's parse of the address
        raise SchedulerError(f"--scheduler '{address}': cannot connect ({error})") from None
    except Exception as error:  # a comm that speaks something else
        raise SchedulerError(f"--scheduler '{address}': not a Dask scheduler "
                             f"({type(error).__name__}: {error})") from None
    if not isinstance(answer, dict) or answer.get("type") != "Scheduler":
        raise SchedulerError(f"--scheduler '{address}': not a Dask scheduler (it answered "
                             f"{str(answer)[:80]!r})")
    return answer


def _dask_modules():
    """(dask, distributed), imported; SchedulerError naming a malformed Dask
    configuration file (dask reads them as it is imported) or a connect
    timeout that is no duration (DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=x:
    the cluster would fail only after its start)."""
    try:
        # deferred: about 1 s, and reading Dask's configuration, for Dask runs only
        import dask
        import distributed  # also loads the "distributed" defaults
    except ValueError as error:  # dask's own: "A dask config file at ... is malformed"
        raise SchedulerError(f"Dask's configuration: {str(error).splitlines()[0]}") from None
    for name, value in dask.config.get("distributed.comm.timeouts", {}).items():
        try:
            dask.utils.parse_timedelta(value)
        except (KeyError, TypeError, ValueError):  # parse_timedelta's own
            variable = f"DASK_DISTRIBUTED__COMM__TIMEOUTS__{name.upper()}"
            raise SchedulerError(
                f"Dask's configuration: distributed.comm.timeouts.{name} = {value!r} is not a "
                f"duration such as '30s' (set by {variable} or a Dask config file)") from None
    return dask, distributed


def _check_loopback(timeout: float = 5.0) -> None:
    """SchedulerError unless a connection to 127.0.0.1 succeeds within
    `timeout` s: a LocalCluster listens there only, and without a loopback
    interface it fails after 60 s ("Cluster failed to start")."""
    try:
        with socket.create_server(("127.0.0.1", 0)) as server, \
                socket.create_connection(server.getsockname(), timeout=timeout):
            pass
    except OSError as error:
        raise SchedulerError(
            "the local Dask cluster needs the loopback interface, and 127.0.0.1 does not "
            f"connect here ({error.strerror or error}); run with --jobs 1 to run the jobs "
            "in this process") from None


def worker_count(num_jobs: int | None, num_tasks: int) -> int:
    """The worker processes for `num_tasks` tasks: `num_jobs` (None: all
    cores), never more than the tasks."""
    requested = (os.cpu_count() or 1) if num_jobs is None else int(num_jobs)
    return max(1, min(requested, num_tasks))


def PrintProgress(label: str, done: int, total: int, start: float) -> None:
    """A one-line progress bar on stderr: `label [###...] done/total, seconds`."""
    width = 30
    filled = int(width * done / total) if total else width
    print(f"\r  {label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total}, "
          f"{time.perf_counter() - start:6.1f} s", end="", file=sys.stderr, flush=True)


def _client(num_workers: int, scheduler: str | None):
    """A dask.distributed Client of `scheduler`, or of a new LocalCluster of
    `num_workers` processes listening on localhost only (scheduler, workers and
    the HTTP server, on free ports), without Dask's statistical profiler."""
    dask, distributed = _dask_modules()
    Client, LocalCluster = distributed.Client, distributed.LocalCluster
    if scheduler is not None:
        _probe_scheduler(scheduler, CONNECT_TIMEOUT)
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT:g}s")
        except (OSError, TimeoutError, ValueError) as error:  # Client's, as the probe's
            raise SchedulerError(f"--scheduler '{scheduler}': cannot connect "
                                 f"({error})") from None
        try:
            client.wait_for_workers(1, timeout=WORKER_WAIT)
        except TimeoutError:
            client.close()
            raise SchedulerError(f"--scheduler '{scheduler}': no worker joined within "
                                 f"{WORKER_WAIT:g} s (start one with `dask worker "
                                 f"{scheduler}`)") from None
        return client
    # The profiler (the dashboard's "profile") samples each worker's task thread
    # every 10 ms: 6 % of a sweep impact's CPU, for a page nobody opens. The
    # workers inherit the setting when they start, inside this block. The
    # import above comes first: set's exit would otherwise drop the whole
    # "distributed" section that importing distributed loads inside it.
    # silence_logs: the cluster's own log lines (a worker's heartbeat that meets
    # the closed scheduler as the run ends prints a CommClosedError traceback);
    # a task's error still reaches this process through its future.
    # The worker processes start with SIGINT ignored (inherited; Python then
    # installs no KeyboardInterrupt handler in them): a terminal's Ctrl-C to the
    # whole process group interrupts this process alone, which cancels the
    # tasks and closes the cluster, instead of printing a traceback per worker.
    _check_loopback()
    # Decided here, before the workers start: a missing numba cache is said
    # once, by this process (the workers inherit that it was), not by each.
    compiled_kernels_available()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with dask.config.set({"distributed.worker.profile.enabled": False}):
            cluster = LocalCluster(n_workers=num_workers, threads_per_worker=1,
                                   processes=True, host="127.0.0.1",
                                   dashboard_address="127.0.0.1:0",
                                   silence_logs=logging.CRITICAL)
    except (KeyError, RuntimeError, TypeError, ValueError) as error:  # Dask's, at its start
        raise SchedulerError(f"the local Dask cluster did not start ({error}); check Dask's "
                             "configuration (DASK_* variables, ~/.config/dask) or run with "
                             "--jobs 1") from None
    finally:
        signal.signal(signal.SIGINT, previous)
    return Client(cluster)


def _lost(name: str, done: int, total: int) -> SchedulerError:
    """The error of a cluster whose scheduler went away (killed, or its
    connection lost): Dask cancels every future (FuturesCancelledError)."""
    return SchedulerError(f"{name}: the scheduler was lost mid-run ({done} of {total} jobs "
                          "done); stopped")


def RunJobs(function: typing.Callable[[Job], Result], jobs: typing.Sequence[Job],
            num_workers: int = 1, scheduler: str | None = None,
            progress: str | None = None) -> list[Result]:
    """function(job) for every job, in job order. In this process when
    `num_workers` is 1 and there is no `scheduler`; otherwise as Dask tasks
    (see the module docstring). `progress` labels a progress bar on stderr
    (None: none). The first exception a job raises is raised here, and the
    other tasks are cancelled."""
    local = num_workers <= 1 and scheduler is None
    client = None if local else _client(num_workers, scheduler)
    start = time.perf_counter()
    results: list = [None] * len(jobs)
    if progress:
        PrintProgress(progress, 0, len(jobs), start)
    if client is None:
        for index, job in enumerate(jobs):
            results[index] = function(job)
            if progress:
                PrintProgress(progress, index + 1, len(jobs), start)
    else:
        # deferred: distributed, for Dask runs only (_dask_modules imported it)
        from distributed import wait
        from distributed.utils import silence_logging_cmgr
        # Dask's log lines silenced, as a LocalCluster's silence_logs does: a
        # lost scheduler logs a traceback per reconnect, besides our error.
        with silence_logging_cmgr(logging.CRITICAL):
            name = f"--scheduler '{scheduler}'" if scheduler else "the local cluster"
            futures = []
            try:
                futures = client.map(function, list(jobs), pure=False)
                index_of = {future.key: index for index, future in enumerate(futures)}
                pending, done = set(futures), 0
                while pending:
                    try:
                        finished, pending = wait(pending, timeout=PROGRESS_DEADLINE,
                                                 return_when="FIRST_COMPLETED")
                    except TimeoutError:
                        workers = len(client.scheduler_info().get("workers", {}))
                        raise SchedulerError(
                            f"{name}: no task finished in {PROGRESS_DEADLINE:g} s ({done} of "
                            f"{len(jobs)} done, {workers} workers); stopped") from None
                    except concurrent.futures.CancelledError:  # the scheduler went away
                        raise _lost(name, done, len(jobs)) from None
                    for future in finished:
                        try:
                            results[index_of[future.key]] = future.result()
                        except concurrent.futures.CancelledError:  # the same, for this task
                            raise _lost(name, done, len(jobs)) from None
                        done += 1
                    if progress:
                        PrintProgress(progress, done, len(jobs), start)
            except BaseException:
                client.cancel(futures)
                if progress:
                    print(file=sys.stderr)  # the error's line after the bar's
                raise
            finally:
                cluster = client.cluster  # None on an existing cluster: left running
                client.close()
                if cluster is not None:
                    cluster.close()
    if progress:
        print(file=sys.stderr)
    return results


class BatchResults(typing.NamedTuple):
    """What RunBatch returns: the results in job order and how the batch ran."""
    results: list
    run: RunInfo


def RunBatch(function: typing.Callable[[Job], Result], jobs: typing.Sequence[Job],
             num_jobs: int | None = None, scheduler: str | None = None,
             progress: str | None = None) -> BatchResults:
    """RunJobs(function, jobs) on worker_count(num_jobs, len(jobs)) local
    processes, or on the cluster at `scheduler`, timed: the results in job
    order and the RunInfo (workers None and the scheduler's address when the
    jobs went to `scheduler`)."""
    workers = worker_count(num_jobs, len(jobs))
    start = time.perf_counter()
    results = RunJobs(function, jobs, num_workers=workers, scheduler=scheduler,
                      progress=progress)
    return BatchResults(results, RunInfo(
        workers=None if scheduler else workers, scheduler=scheduler,
        num_impacts=len(results), wall_time=time.perf_counter() - start))
