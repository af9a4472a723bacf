"""Run many independent tasks on local processes or a Dask cluster, resumably.

One runner serves every many-grasp job (Table 2's 1,800 grasps, the 243 experiment runs, a
user's grid).  A sweep is

* a list of **tasks**: dicts of JSON-able parameters, each with a unique string ``task_id``;
* a **task function**: an importable top-level callable, given as ``"module:function"`` or as
  the callable itself, called as ``fn(task, seed)`` with the task dict and the task's own seed
  (an ``int``; make a generator with ``numpy.random.default_rng(seed)``) and returning a
  JSON-able dict;
* a **results file**: JSON lines, one line per finished task, appended, flushed and fsynced
  the moment the task finishes.  Started again on the same file, a sweep reads it, skips the
  task_ids already there and runs only the rest, so an interrupted sweep resumes where it
  stopped and no finished result is lost or computed twice.  A truncated last line (a crash
  mid-write) is dropped and its task run again.

Each task's seed comes from the sweep seed and the task's ``task_id`` through
:class:`numpy.random.SeedSequence` (the id, hashed, is the ``spawn_key``), never from the
order in which workers pick tasks up: the same sweep seed gives the same results whatever
the number of workers or the backend, and adding tasks to a sweep does not change the seeds
of the others.

By default tasks run on local worker processes started with the *spawn* method (MuJoCo's GL
state does not survive a fork); ``workers=0`` runs them in the calling process.  With
``dask_address`` they go to a Dask distributed scheduler (``dask.distributed.Client``).
Rows are written in completion order; :func:`load_results` returns them in task order.

A task function marked with :func:`grouped` names which tasks belong together (for a grasp,
the tasks planned in the same scene): the runner runs each group's tasks one after another on
one worker, so that the worker can keep what they share (results and seeds do not change).

Example::

    tasks = [{"task_id": f"g{i:04d}", "diameter": d} for i, d in enumerate(diameters)]
    report = run_sweep(tasks, "mypackage.grasps:one_grasp", "renders/sweep.jsonl", seed=7)
    rows = report.rows            # one dict per task, in task order
"""

from __future__ import annotations

import collections
import hashlib
import importlib
import json
import math
import multiprocessing
import os
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from prehension.errors import InvalidInputError, PrehensionError
from prehension.fileio import write_text

#: A task function: ``fn(task, seed) -> result``.
TaskFunction = Callable[[dict[str, Any], int], Mapping[str, Any]]
OnError = Literal["raise", "record"]

_ROW_KEYS = ("task_id", "index", "sweep_seed", "seed", "task", "result", "error", "elapsed_s")


class SweepError(PrehensionError):
    """A task of a sweep failed (the message names the task and carries its traceback)."""

    def __init__(self, task_id: str, message: str) -> None:
        super().__init__(f"task {task_id!r} failed: {message}")
        self.task_id = task_id


@dataclass(frozen=True)
class SweepReport:
    """What a call of :func:`run_sweep` did.

    Attributes:
        path: the results file.
        n_tasks: tasks in the sweep.
        n_skipped: tasks already in the results file when the call started.
        n_ran: tasks run by this call.
        n_failed: tasks of this call that raised (recorded with ``on_error="record"``).
        elapsed_s: wall time of the call [s].
        rows: every row of the results file that belongs to the sweep's tasks, in task order.
    """

    path: Path
    n_tasks: int
    n_skipped: int
    n_ran: int
    n_failed: int
    elapsed_s: float
    rows: list[dict[str, Any]] = field(repr=False)

    @property
    def complete(self) -> bool:
        """Whether every task has a row."""
        return len(self.rows) == self.n_tasks

    @property
    def results(self) -> list[dict[str, Any] | None]:
        """The result dicts in task order (``None`` for a recorded failure)."""
        return [r["result"] for r in self.rows]


# --------------------------------------------------------------------------------------------
# Seeds and task functions


def _id_key(task_id: str) -> tuple[int, ...]:
    """A task_id as a ``spawn_key``: its SHA-256 as eight 32-bit words."""
    digest = hashlib.sha256(task_id.encode("utf-8")).digest()
    return tuple(int.from_bytes(digest[i : i + 4], "little") for i in range(0, 32, 4))


def task_seed(sweep_seed: int, task_id: str) -> int:
    """The seed of one task: a 64-bit integer from the sweep seed and the task's id.

    Args:
        sweep_seed: the sweep's seed, a non-negative integer.
        task_id: the task's id.

    Returns:
        An integer in [0, 2**64), the same on every machine and for every worker count.
    """
    _check_seed(sweep_seed)
    ss = np.random.SeedSequence(entropy=int(sweep_seed), spawn_key=_id_key(str(task_id)))
    return int(ss.generate_state(1, dtype=np.uint64)[0])


def _check_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or int(seed) < 0:
        raise InvalidInputError("seed", f"must be a non-negative integer, got {seed!r}")
    return int(seed)


#: The attribute by which :func:`grouped` marks a task function.
_GROUP_ATTR = "__sweep_group__"
#: Most tasks of a group that one worker runs in a row (:func:`grouped`).
GROUP_RUN = 4


def grouped(
    key: Callable[[Mapping[str, Any]], object],
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Mark a task function's tasks as grouped by ``key(task)`` (a hashable value).

    :func:`run_sweep` runs the pending tasks of a group one after another, on one worker
    process (in the order of the group's first task; a large group in runs of at most
    :data:`GROUP_RUN` tasks, and a worker out of work takes over the last tasks of another's
    run, so that the workers stay evenly loaded), so that a worker can reuse what the tasks
    of a group share, e.g. a composed scene.  Seeds, results and rows
    are those of an ungrouped sweep; only the order in which the tasks run changes.

    Example::

        @grouped(lambda task: (task["x"], task["y"]))
        def one_grasp(task, seed): ...
    """

    def mark(fn: Callable[..., Any]) -> Callable[..., Any]:
        setattr(fn, _GROUP_ATTR, key)
        return fn

    return mark


def _groups(jobs: list[tuple[dict[str, Any], int]], fn: Callable[..., Any]) -> list[list[int]]:
    """The jobs' indices in runs of one group each (:func:`grouped`; at most
    :data:`GROUP_RUN` long), in the order of their first job; one job a run when ``fn`` is
    not grouped."""
    key = getattr(fn, _GROUP_ATTR, None)
    if key is None:
        return [[i] for i in range(len(jobs))]
    by_key: dict[object, list[int]] = {}
    for i, (task, _) in enumerate(jobs):
        by_key.setdefault(key(task), []).append(i)
    return [g[k : k + GROUP_RUN] for g in by_key.values() for k in range(0, len(g), GROUP_RUN)]


def function_reference(fn: str | Callable[..., Any]) -> str | Callable[..., Any]:
    """``fn`` as a ``"module:qualname"`` string where it is importable, else ``fn`` itself.

    Raises:
        InvalidInputError: ``fn`` is a string that does not name an importable callable, or
            a callable that is not a top-level function (a lambda or a nested function).
    """
    if isinstance(fn, str):
        resolve_function(fn)
        return fn
    if not callable(fn):
        raise InvalidInputError("fn", f"must be a callable or 'module:function', got {fn!r}")
    module = getattr(fn, "__module__", None)
    qualname = getattr(fn, "__qualname__", "")
    if not module or "<" in qualname:
        raise InvalidInputError(
            "fn", f"must be an importable top-level function, got {qualname or fn!r}"
        )
    if module == "__main__":
        return fn  # pickled by reference to __main__ (spawn re-imports it as __mp_main__)
    return f"{module}:{qualname}"


_RESOLVED: dict[str, Callable[..., Any]] = {}


def resolve_function(ref: str | Callable[..., Any]) -> Callable[..., Any]:
    """The callable named by ``"module:function"`` (cached per process), or ``ref`` itself."""
    if not isinstance(ref, str):
        return ref
    cached = _RESOLVED.get(ref)
    if cached is not None:
        return cached
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        raise InvalidInputError("fn", f"must look like 'package.module:function', got {ref!r}")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise InvalidInputError("fn", f"cannot import module {module_name!r}: {exc}") from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise InvalidInputError("fn", f"{module_name!r} has no attribute {attr!r}") from None
    if not callable(obj):
        raise InvalidInputError("fn", f"{ref!r} is not callable")
    _RESOLVED[ref] = obj
    return obj


def _execute(
    ref: str | Callable[..., Any], task: dict[str, Any], seed: int, on_error: str
) -> tuple[dict[str, Any] | None, str | None, float]:
    """Run one task (in a worker): its result, or its error text, and its wall time [s]."""
    t0 = time.perf_counter()
    fn = resolve_function(ref)
    try:
        result = fn(dict(task), seed)
        if not isinstance(result, Mapping):
            raise TypeError(f"the task function must return a dict, got {type(result).__name__}")
        out = _normalise(dict(result))
    except Exception:
        if on_error == "raise":
            raise
        return None, traceback.format_exc(), time.perf_counter() - t0
    return out, None, time.perf_counter() - t0


# --------------------------------------------------------------------------------------------
# JSON


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON-able")


def _finite(obj: Any) -> Any:
    """``obj`` with every NaN or infinite number replaced by ``None`` (JSON ``null``)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (np.ndarray, np.generic)):
        return _finite(obj.tolist())
    return obj


def _dumps(obj: Any) -> str:
    """One JSON line; NaN and infinity become ``null`` (strict JSON: every reader takes it)."""
    try:
        return json.dumps(
            obj, default=_json_default, separators=(",", ":"), sort_keys=False, allow_nan=False
        )
    except ValueError:
        return json.dumps(
            _finite(obj), default=_json_default, separators=(",", ":"), allow_nan=False
        )


def _loads(line: bytes | str) -> Any:
    """A JSON line as written by :func:`_dumps`; a ``NaN`` or ``Infinity`` of an older file
    reads as ``None``, so that no row holds a NaN."""
    return json.loads(line, parse_constant=lambda _: None)


def _normalise(obj: Any) -> Any:
    """``obj`` as it reads back from JSON (tuples become lists, numpy scalars numbers)."""
    return _loads(_dumps(obj))


def _check_tasks(tasks: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    if isinstance(tasks, (str, bytes, Mapping)):
        raise InvalidInputError("tasks", "must be a sequence of dicts, each with a 'task_id'")
    out: list[dict[str, Any]] = []
    seen: set[str] = set()
    for i, task in enumerate(tasks):
        if not isinstance(task, Mapping):
            raise InvalidInputError(f"tasks[{i}]", f"must be a dict, got {type(task).__name__}")
        tid = task.get("task_id")
        if not isinstance(tid, str) or not tid:
            raise InvalidInputError(
                f"tasks[{i}].task_id", f"must be a non-empty string, got {tid!r}"
            )
        if tid in seen:
            raise InvalidInputError(f"tasks[{i}].task_id", f"{tid!r} is not unique")
        seen.add(tid)
        try:
            out.append(_normalise(dict(task)))
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"tasks[{i}]", f"must hold JSON-able values: {exc}") from None
    return out


# --------------------------------------------------------------------------------------------
# The results file


def _read_lines(path: Path) -> tuple[list[dict[str, Any]], bool]:
    """The rows of a results file and whether its last line was truncated.

    Raises:
        InvalidInputError: a line other than the last is not a JSON object.
    """
    if not path.exists():
        return [], False
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    tail = lines.pop()  # b"" when the file ends with a newline
    rows: list[dict[str, Any]] = []
    truncated = False
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            row = _loads(line)
        except ValueError:
            row = None
        if not isinstance(row, dict) or "task_id" not in row:
            raise InvalidInputError(
                "results", f"{path}: line {n} is not a result row; the file is corrupt"
            )
        rows.append(row)
    if tail.strip():
        # The last line has no newline: a crash cut it short (or it is complete but unflushed
        # of its newline); either way it is dropped and the task runs again.
        truncated = True
    return rows, truncated


def _rewrite(path: Path, rows: list[dict[str, Any]]) -> None:
    """Replace the results file by ``rows``, atomically (:mod:`prehension.fileio`)."""
    write_text(path, "".join(_dumps(row) + "\n" for row in rows))


def load_results(
    path: str | os.PathLike[str], tasks: Sequence[Mapping[str, Any]] | None = None
) -> list[dict[str, Any]]:
    """The rows of a results file, in task order.

    Each row holds ``task_id``, ``index`` (the task's position in the sweep), ``sweep_seed``,
    ``seed`` (the task's own), ``task`` (its parameters), ``result`` (the task function's dict,
    ``None`` for a recorded failure), ``error`` (``None``, or the failure's traceback) and
    ``elapsed_s`` (the task's wall time [s]).

    Args:
        path: the results file (JSON lines); a truncated last line is ignored.
        tasks: when given, only the rows of these tasks, in this order (tasks without a row
            are left out); otherwise every row, sorted by its recorded ``index``.

    Raises:
        InvalidInputError: the file is missing or corrupt before its last line.
    """
    p = Path(path)
    if not p.is_file():
        raise InvalidInputError("path", f"results file not found: {p}")
    rows, _ = _read_lines(p)
    by_id: dict[str, dict[str, Any]] = {}
    for row in rows:
        by_id.setdefault(str(row["task_id"]), row)
    if tasks is None:
        return sorted(by_id.values(), key=lambda r: (_index(r), str(r["task_id"])))
    order = [str(t["task_id"]) for t in _check_tasks(tasks)]
    return [by_id[tid] for tid in order if tid in by_id]


def _index(row: Mapping[str, Any]) -> int:
    """A row's recorded ``index`` (rows without a usable one sort last)."""
    index = row.get("index")
    return index if isinstance(index, int) and not isinstance(index, bool) else 2**62


class _Log:
    """The results file opened for appending; every row flushed and fsynced at once."""

    def __init__(self, path: Path, fsync: bool) -> None:
        self._f = open(path, "a", encoding="utf-8")  # noqa: SIM115 - closed in close()
        self._fsync = fsync

    def append(self, row: dict[str, Any]) -> None:
        self._f.write(_dumps(row) + "\n")
        self._f.flush()
        if self._fsync:
            os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


# --------------------------------------------------------------------------------------------
# The runner


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def run_sweep(
    tasks: Sequence[Mapping[str, Any]],
    fn: str | TaskFunction,
    results: str | os.PathLike[str],
    *,
    seed: int = 0,
    workers: int | None = None,
    dask_address: str | None = None,
    progress: bool = True,
    max_tasks: int | None = None,
    on_error: OnError = "raise",
    fsync: bool = True,
    desc: str = "sweep",
) -> SweepReport:
    """Run every task not yet in ``results`` and append each finished one to it at once.

    Args:
        tasks: task dicts, each with a unique string ``task_id``; all values JSON-able.
        fn: the task function, ``"module:function"`` or an importable top-level callable,
            called as ``fn(task, seed)`` and returning a JSON-able dict (numpy arrays and
            scalars are converted).
        results: the results file (JSON lines); created with its folder if missing.
        seed: the sweep seed, a non-negative integer; each task's seed is
            :func:`task_seed` ``(seed, task_id)``.
        workers: local worker processes (spawn start method); default all cores; ``0`` runs
            the tasks one by one in the calling process.  Ignored with ``dask_address``.
        dask_address: address of a Dask distributed scheduler (``"tcp://host:8786"``) to send
            the tasks to instead of local processes.
        progress: show a tqdm progress bar (on stderr).
        max_tasks: run at most this many of the pending tasks (in task order) and stop; the
            next call resumes.  ``None``: all of them.
        on_error: ``"raise"`` (default): a failing task stops the sweep with a
            :class:`SweepError` once the tasks already running have finished and been
            written; ``"record"``: the failure is written as a row (``result`` ``None``,
            ``error`` the traceback) and the sweep goes on.  A recorded failure counts as done.
        fsync: fsync the file after every row (default); off, rows are only flushed.
        desc: label of the progress bar.

    Returns:
        A :class:`SweepReport`, with every row of the sweep's tasks in task order.

    Raises:
        InvalidInputError: bad tasks, function, seed, workers or results file; or the results
            file holds a row for one of the task_ids with other parameters or another seed
            (it belongs to another sweep: use a new file).
        SweepError: a task raised (``on_error="raise"``).
    """
    t_start = time.perf_counter()
    task_list = _check_tasks(tasks)
    sweep_seed = _check_seed(seed)
    ref = function_reference(fn)
    if on_error not in ("raise", "record"):
        raise InvalidInputError("on_error", f"must be 'raise' or 'record', got {on_error!r}")
    if dask_address is None:
        n_workers = default_workers() if workers is None else workers
        if isinstance(n_workers, bool) or not isinstance(n_workers, (int, np.integer)):
            raise InvalidInputError("workers", f"must be an integer >= 0, got {workers!r}")
        if n_workers < 0:
            raise InvalidInputError("workers", f"must be an integer >= 0, got {workers}")
        n_workers = int(n_workers)
    elif not isinstance(dask_address, str) or not dask_address:
        raise InvalidInputError(
            "dask_address",
            f"must be a scheduler address like 'tcp://host:8786', got {dask_address!r}",
        )
    if max_tasks is not None and (
        isinstance(max_tasks, bool) or not isinstance(max_tasks, (int, np.integer)) or max_tasks < 0
    ):
        raise InvalidInputError("max_tasks", f"must be None or an integer >= 0, got {max_tasks!r}")

    path = Path(results)
    if path.exists() and not path.is_file():
        raise InvalidInputError("results", f"{path} is not a file")
    path.parent.mkdir(parents=True, exist_ok=True)
    old_rows, truncated = _read_lines(path)
    if truncated:
        _rewrite(path, old_rows)
    index_of = {t["task_id"]: i for i, t in enumerate(task_list)}
    done: set[str] = set()
    for row in old_rows:
        tid = str(row["task_id"])
        if tid not in index_of:
            continue  # another sweep's row in the same file: kept, not ours
        task = task_list[index_of[tid]]
        if row.get("task") != task:
            raise InvalidInputError(
                "tasks",
                f"task {tid!r} is recorded in {path} with other parameters "
                f"({row.get('task')!r}); use a new results file",
            )
        if row.get("sweep_seed") != sweep_seed:
            raise InvalidInputError(
                "seed",
                f"{path} was written with seed {row.get('sweep_seed')!r}, not {sweep_seed}; "
                "use a new results file",
            )
        done.add(tid)

    pending = [t for t in task_list if t["task_id"] not in done]
    if max_tasks is not None:
        pending = pending[: int(max_tasks)]
    jobs = [(t, task_seed(sweep_seed, t["task_id"])) for t in pending]
    groups = _groups(jobs, resolve_function(ref))

    n_ran = n_failed = 0
    first_error: SweepError | None = None
    log = _Log(path, fsync)
    bar = _progress_bar(len(task_list), len(done), desc, progress)
    try:
        if dask_address is not None:
            outcomes = _run_dask(jobs, ref, on_error, dask_address)
        elif n_workers == 0:
            outcomes = _run_inline([jobs[i] for g in groups for i in g], ref, on_error)
        else:
            outcomes = _run_processes(
                [[jobs[i] for i in g] for g in groups], ref, on_error, n_workers
            )
        for task, tseed, outcome in outcomes:
            if isinstance(outcome, BaseException):
                if first_error is None:
                    first_error = _as_sweep_error(task["task_id"], outcome)
                continue
            result, error, elapsed = outcome
            log.append(
                {
                    "task_id": task["task_id"],
                    "index": index_of[task["task_id"]],
                    "sweep_seed": sweep_seed,
                    "seed": tseed,
                    "task": task,
                    "result": result,
                    "error": error,
                    "elapsed_s": round(elapsed, 6),
                }
            )
            n_ran += 1
            n_failed += error is not None
            if bar is not None:
                bar.update(1)
    finally:
        log.close()
        if bar is not None:
            bar.close()
    if first_error is not None:
        raise first_error
    rows = load_results(path, task_list)
    return SweepReport(
        path=path,
        n_tasks=len(task_list),
        n_skipped=len(done),
        n_ran=n_ran,
        n_failed=n_failed,
        elapsed_s=time.perf_counter() - t_start,
        rows=rows,
    )


_Outcome = tuple[dict[str, Any] | None, str | None, float]
_Yield = Iterator[tuple[dict[str, Any], int, "_Outcome | BaseException"]]


def _as_sweep_error(task_id: str, exc: BaseException) -> SweepError:
    if isinstance(exc, SweepError):
        return exc
    text = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    cause = exc.__cause__
    if cause is not None and "RemoteTraceback" in type(cause).__name__:
        text += "\n" + str(cause).strip()
    err = SweepError(task_id, text)
    err.__cause__ = exc
    return err


def _progress_bar(total: int, initial: int, desc: str, enabled: bool) -> Any:
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit="task", dynamic_ncols=True)


def _run_inline(jobs: list[tuple[dict[str, Any], int]], ref: Any, on_error: str) -> _Yield:
    for task, tseed in jobs:
        try:
            outcome: _Outcome | BaseException = _execute(ref, task, tseed, on_error)
        except Exception as exc:
            outcome = exc
        yield task, tseed, outcome
        if isinstance(outcome, BaseException):
            return


class _Dispatch:
    """Which job each of ``n`` workers runs next: the rest of its current run of a group
    (:func:`grouped`), else the next run, else (once every run is handed out) the last job
    of the run with the most jobs left on another worker, so that no worker idles while
    jobs remain.

    A worker still busy with a job is handed a further one ahead of time (so that it need
    not wait for the next between two) only from its own run, or while at least ``n`` jobs
    are left to hand out: the last few jobs wait for the workers that finish first, rather
    than queue behind a long job (Table 2's three chains of grasps on two workers: the
    shortest two on one worker while the longest runs on the other, not the longest and
    the shortest on one).
    """

    def __init__(self, runs: list[list[tuple[dict[str, Any], int]]], n: int) -> None:
        self._runs = iter(runs)
        self._n = n
        self._unhanded = sum(len(r) for r in runs)
        self._left: list[collections.deque[tuple[dict[str, Any], int]]] = [
            collections.deque() for _ in range(n)
        ]

    def next_job(self, worker: int, busy: bool = False) -> tuple[dict[str, Any], int] | None:
        """The next job of ``worker`` (``busy``: still running one), or ``None`` when no job
        is left (or none is to be handed to a busy worker yet)."""
        mine = self._left[worker]
        if not mine:
            if busy and self._unhanded < self._n:
                return None
            run = next(self._runs, None)
            if run is not None:
                mine.extend(run)
            else:
                other = max(self._left, key=len)
                if not other:
                    return None
                self._unhanded -= 1
                return other.pop()
        self._unhanded -= 1
        return mine.popleft()


def _run_processes(
    runs: list[list[tuple[dict[str, Any], int]]], ref: Any, on_error: str, n_workers: int
) -> _Yield:
    """Run the jobs on ``n_workers`` processes, the jobs of a run on one of them, in order
    (but for a run's last jobs taken over by an idle worker, see :class:`_Dispatch`)."""
    if not runs:
        return
    ctx = multiprocessing.get_context("spawn")
    n = min(n_workers, sum(len(r) for r in runs))
    # One single-process pool a worker, so that a run's jobs all go to the same process.
    executors = [ProcessPoolExecutor(max_workers=1, mp_context=ctx) for _ in range(n)]
    try:
        # Keep a bounded window of tasks in flight (two a worker), so a failure stops the
        # sweep quickly and an interrupt leaves few tasks half-done.
        dispatch = _Dispatch(runs, n)
        running: dict[Future[_Outcome], tuple[dict[str, Any], int, int]] = {}
        load = [0] * n
        failed = False

        def fill() -> None:
            while not failed:
                w = min(range(n), key=load.__getitem__)
                if load[w] >= 2:
                    return
                job = dispatch.next_job(w, busy=load[w] > 0)
                if job is None:
                    return
                fut = executors[w].submit(_execute, ref, job[0], job[1], on_error)
                running[fut] = (job[0], job[1], w)
                load[w] += 1

        fill()
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                task, tseed, w = running.pop(fut)
                load[w] -= 1
                exc = fut.exception()
                if exc is not None:
                    failed = True
                    yield task, tseed, exc
                else:
                    yield task, tseed, fut.result()
            fill()
    finally:
        for executor in executors:
            executor.shutdown(wait=True, cancel_futures=True)


def _run_dask(
    jobs: list[tuple[dict[str, Any], int]], ref: Any, on_error: str, address: str
) -> _Yield:
    if not jobs:
        return
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InvalidInputError(
            "dask_address", "needs dask.distributed: pip install 'prehension[sweep]'"
        ) from None
    try:
        client = Client(address, timeout=30, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise InvalidInputError(
            "dask_address", f"cannot reach a Dask scheduler at {address!r}: {exc}"
        ) from None
    try:
        futures = {}
        for task, tseed in jobs:
            key = f"prehension-{task['task_id']}-{tseed:x}"
            fut = client.submit(_execute, ref, task, tseed, on_error, key=key, pure=False)
            futures[fut.key] = (fut, task, tseed)
        failed = False
        for fut in as_completed([f for f, _, _ in futures.values()], loop=client.loop):
            _, task, tseed = futures[fut.key]
            if failed and fut.status != "finished":
                continue  # cancelled after the failure
            try:
                outcome: _Outcome | BaseException = fut.result()
            except Exception as exc:
                outcome = exc
                failed = True
                client.cancel([f for f, _, _ in futures.values() if not f.done()])
            yield task, tseed, outcome
    finally:
        client.close()


# --------------------------------------------------------------------------------------------
# Example task functions (cheap, real; for smoke tests of a cluster and for the tests)


def draw_numbers(task: dict[str, Any], seed: int) -> dict[str, Any]:
    """Draw ``task["n"]`` (default 4) uniform numbers from the task's seed.

    Args:
        task: a task dict; ``n`` (int, default 4) is how many numbers to draw.
        seed: the task's seed.

    Returns:
        ``{"draws": [...], "sum": float}``.
    """
    n = int(task.get("n", 4))
    rng = np.random.default_rng(seed)
    draws = rng.random(n)
    return {"draws": draws.tolist(), "sum": float(draws.sum())}


def scene_forward(task: dict[str, Any], seed: int) -> dict[str, Any]:
    """Compose a scene with a cylinder and run MuJoCo's forward kinematics at a random posture.

    Args:
        task: ``x``, ``y`` (the cylinder's centre [m]) and ``diameter`` [m].
        seed: the task's seed; it draws a posture uniformly within the joint limits.

    Returns:
        The posture [rad] (9 numbers), the pad aperture [m] at that posture and the number of
        contacts MuJoCo finds there.
    """
    import mujoco

    from prehension.model import INDEX_PAD_SITE, THUMB_PAD_SITE
    from prehension.scene import Cylinder, compose

    scene = compose(
        Cylinder(pos=(float(task["x"]), float(task["y"])), diameter=float(task["diameter"]))
    )
    rng = np.random.default_rng(seed)
    arm = scene.arm
    posture = rng.uniform(arm.lower, arm.upper)
    d = scene.data(posture)
    mujoco.mj_forward(scene.model, d)
    gap = d.site(INDEX_PAD_SITE).xpos - d.site(THUMB_PAD_SITE).xpos
    return {
        "posture": posture.tolist(),
        "aperture_m": float(math.hypot(gap[0], gap[1])),
        "ncon": int(d.ncon),
    }


__all__ = [
    "GROUP_RUN",
    "SweepError",
    "SweepReport",
    "TaskFunction",
    "default_workers",
    "draw_numbers",
    "function_reference",
    "grouped",
    "load_results",
    "resolve_function",
    "run_sweep",
    "scene_forward",
    "task_seed",
]
