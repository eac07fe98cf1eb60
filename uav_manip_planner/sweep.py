"""Running a benchmark's jobs: on a local process pool (the default) or on Ray, with a progress bar.

Both backends call the same worker function on the same job dictionaries and
yield ``(job, row)`` as runs finish; the caller sorts the rows, so the tables
do not depend on the backend or the order of completion. On Ray the worker's
plan file is sent back with its row and written here, under the job's
``out``: a cluster's nodes need the project installed, not the output folder
(docs/benchmark.md).
"""
from __future__ import annotations

import os
import socket
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Callable, Iterator, List, Optional, TextIO, Tuple

BACKENDS = ("pool", "ray")
# A local Ray of our own keeps its object store small: rows and plan files are kilobytes.
LOCAL_RAY_OBJECT_STORE_BYTES = 200 * 1024 * 1024
# Ray's switch for a Ray of one machine, read when ray is imported: every Ray process then listens on
# 127.0.0.1 (without it a local Ray listens on the machine's network address).
LOCAL_RAY_ENV = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
CONNECT_TIMEOUT_S = 10.0

Worker = Callable[[dict], dict]


class ProgressBar:
    """A progress bar on a stream (stderr): redrawn in place on a terminal, one line per finished run
    otherwise (logs, pipes). Each line reads ``[done/total elapsed s] |bar| text``."""

    def __init__(self, total: int, stream: Optional[TextIO] = None, width: int = 24):
        self.total, self.done, self.width = total, 0, width
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()

    def line(self, text: str = "") -> str:
        filled = int(round(self.width * self.done / self.total)) if self.total else self.width
        return (f"[{self.done}/{self.total} {time.perf_counter() - self.t0:6.0f} s] "
                f"|{'#' * filled}{'-' * (self.width - filled)}| {text}")

    def advance(self, text: str = "", warning: str = "") -> None:
        """One more run finished; ``warning`` (if any) is kept on its own line on a terminal too."""
        self.done += 1
        if self.tty:
            if warning:
                self.stream.write(f"\r\x1b[K{warning}\n")
            self.stream.write(f"\r\x1b[K{self.line(text)}" + ("\n" if self.done == self.total else ""))
        else:
            self.stream.write(self.line(text + (f" {warning}" if warning else "")) + "\n")
        self.stream.flush()


class JobError(RuntimeError):
    """A job's worker raised: the message names the job (all its fields but ``out``) and the error."""

    def __init__(self, job: dict, error: BaseException):
        fields = ", ".join(f"{k}={v!r}" for k, v in job.items() if k != "out")
        super().__init__(f"run {fields}: {type(error).__name__}: {error}")
        self.job = job


def run_pool(worker: Worker, jobs: List[dict], processes: int) -> Iterator[Tuple[dict, dict]]:
    """The jobs on a local pool of ``processes`` worker processes, as they finish. When one raises,
    the jobs not started are cancelled and :class:`JobError` is raised (after the running ones end)."""
    with ProcessPoolExecutor(max_workers=max(1, processes)) as ex:
        futs = {ex.submit(worker, j): j for j in jobs}
        try:
            for f in as_completed(futs):
                try:
                    row = f.result()
                except Exception as e:
                    raise JobError(futs[f], e) from e
                yield futs[f], row
        finally:
            ex.shutdown(wait=False, cancel_futures=True)


def _remote_run(worker: Worker, job: dict) -> Tuple[dict, Optional[str]]:
    """On a Ray worker: run the job with its output in a temporary folder and return the row with
    the text of the plan file it wrote (``row["plan_file"]``, relative to the output folder)."""
    with tempfile.TemporaryDirectory(prefix="uav-manip-bench-") as tmp:
        os.makedirs(os.path.join(tmp, "plans"), exist_ok=True)
        row = worker({**job, "out": tmp})
        path = os.path.join(tmp, row["plan_file"]) if row.get("plan_file") else None
        text = None
        if path and os.path.exists(path):
            with open(path, encoding="utf-8") as f:
                text = f.read()
        return row, text


def run_ray(worker: Worker, jobs: List[dict], address: Optional[str] = None,
            processes: Optional[int] = None) -> Iterator[Tuple[dict, dict]]:
    """The jobs as Ray tasks (one CPU each), as they finish. ``address`` None: a new local Ray of
    this process (``processes`` CPUs), shut down at the end; otherwise the existing cluster at
    ``address`` (``HOST:PORT`` of its head, or ``ray://HOST:PORT`` for Ray Client), which is left
    running. Each plan file comes back with its row and is written under the job's ``out``. A task
    that raises ends the sweep with :class:`JobError` (the driver's exit ends its other tasks)."""
    if address:
        check_address(address)
        import ray
        ray.init(address=address, log_to_driver=False)
    else:
        saved = {k: os.environ.get(k) for k in LOCAL_RAY_ENV}
        os.environ.update({k: v for k, v in LOCAL_RAY_ENV.items() if saved[k] is None})
        try:
            import ray
            ray.init(address="local", num_cpus=max(1, processes or os.cpu_count() or 1), include_dashboard=False,
                     log_to_driver=False, object_store_memory=LOCAL_RAY_OBJECT_STORE_BYTES)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(_remote_run)
        refs = {task.remote(worker, j): j for j in jobs}
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            job = refs[ready[0]]
            try:
                row, text = ray.get(ready[0])
            except Exception as e:
                raise JobError(job, e) from e
            if text is not None:
                path = os.path.join(job["out"], row["plan_file"])
                os.makedirs(os.path.dirname(path), exist_ok=True)
                with open(path, "w", encoding="utf-8") as f:
                    f.write(text)
            yield job, row
    finally:
        ray.shutdown()


def check_address(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Raise ConnectionError (naming the address and the reason) unless something accepts a TCP
    connection at ``address`` (``HOST:PORT`` or ``ray://HOST:PORT``): Ray itself would retry for
    minutes. ValueError when it is not of that form."""
    hostport = address[len("ray://"):] if address.startswith("ray://") else address
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"address {address!r}: expected HOST:PORT or ray://HOST:PORT")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as e:
        raise ConnectionError(f"address {address!r}: no Ray cluster answers there ({e})") from None


def run_jobs(worker: Worker, jobs: List[dict], backend: str = "pool", processes: int = 1,
             address: Optional[str] = None) -> Iterator[Tuple[dict, dict]]:
    """Dispatch to :func:`run_pool` or :func:`run_ray`; ``address`` only with Ray."""
    if backend not in BACKENDS:
        raise ValueError(f"backend {backend!r}: unknown (known: {', '.join(BACKENDS)})")
    if address and backend != "ray":
        raise ValueError(f"address {address!r}: only with backend 'ray' (backend is {backend!r})")
    if backend == "ray":
        return run_ray(worker, jobs, address=address, processes=processes)
    return run_pool(worker, jobs, processes)
