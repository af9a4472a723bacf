"""Tests of the sweep runner: resume, determinism across workers, Dask, a truncated file."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prehension.errors import InvalidInputError
from prehension.sweep import (
    GROUP_RUN,
    SweepError,
    _Dispatch,
    draw_numbers,
    function_reference,
    grouped,
    load_results,
    run_sweep,
    task_seed,
)

DRAWS = "prehension.sweep:draw_numbers"
SCENE = "prehension.sweep:scene_forward"
TESTS_DIR = Path(__file__).resolve().parent


def draw_tasks(n: int) -> list[dict[str, Any]]:
    return [{"task_id": f"d{i:03d}", "n": 3} for i in range(n)]


def scene_tasks(n: int) -> list[dict[str, Any]]:
    rng = np.random.default_rng(5)
    return [
        {
            "task_id": f"s{i:02d}",
            "x": float(rng.uniform(0.0, 0.3)),
            "y": float(rng.uniform(0.45, 0.55)),
            "diameter": float(rng.uniform(0.025, 0.1)),
        }
        for i in range(n)
    ]


def flaky(task: dict[str, Any], seed: int) -> dict[str, Any]:
    """Fails on ``task["fail_on"]`` until ``task["marker"]`` exists (it makes it)."""
    if task["task_id"] == task["fail_on"] and not Path(task["marker"]).exists():
        Path(task["marker"]).touch()
        raise RuntimeError("planned failure")
    return draw_numbers(task, seed)


def slow_draws(task: dict[str, Any], seed: int) -> dict[str, Any]:
    time.sleep(0.05)
    return draw_numbers(task, seed)


_CALLS: list[str] = []  # the task ids this process ran, in order


@grouped(lambda task: task["group"])
def grouped_draws(task: dict[str, Any], seed: int) -> dict[str, Any]:
    """:func:`draw_numbers`, and which process ran the task after how many others."""
    _CALLS.append(task["task_id"])
    return {**draw_numbers(task, seed), "pid": os.getpid(), "nth": len(_CALLS)}


def file_ids(path: Path) -> list[str]:
    return [json.loads(line)["task_id"] for line in path.read_text().splitlines()]


def test_task_seed_depends_on_sweep_seed_and_id_only() -> None:
    a = task_seed(3, "x")
    assert a == task_seed(3, "x")
    assert a != task_seed(4, "x")
    assert a != task_seed(3, "y")
    assert 0 <= a < 2**64


def test_one_and_two_workers_give_identical_results(tmp_path: Path) -> None:
    tasks = scene_tasks(6)
    one = run_sweep(tasks, SCENE, tmp_path / "one.jsonl", seed=11, workers=1, progress=False)
    two = run_sweep(tasks, SCENE, tmp_path / "two.jsonl", seed=11, workers=2, progress=False)
    inline = run_sweep(tasks, SCENE, tmp_path / "in.jsonl", seed=11, workers=0, progress=False)
    assert one.complete and two.complete
    assert [r["task_id"] for r in two.rows] == [t["task_id"] for t in tasks]
    assert one.results == two.results == inline.results
    # The results really depend on the seed (the posture is drawn from it).
    other = run_sweep(tasks, SCENE, tmp_path / "other.jsonl", seed=12, workers=0, progress=False)
    assert other.results != one.results
    r0 = one.results[0]
    assert r0 is not None and len(r0["posture"]) == 9 and r0["aperture_m"] > 0


@pytest.mark.parametrize("workers", [0, 2])
def test_grouped_tasks_run_one_after_another_on_one_process(tmp_path: Path, workers: int) -> None:
    # Three groups, their tasks interleaved in the task list, and a large one.
    tasks = [{"task_id": f"d{i:02d}", "n": 3, "group": i % 3} for i in range(12)]
    tasks += [{"task_id": f"e{i:02d}", "n": 3, "group": 9} for i in range(GROUP_RUN + 3)]
    report = run_sweep(
        tasks, grouped_draws, tmp_path / "g.jsonl", seed=4, workers=workers, progress=False
    )
    assert report.complete
    assert [r["task_id"] for r in report.rows] == [t["task_id"] for t in tasks]
    for g in (0, 1, 2, 9):
        mine = [r["result"] for r in report.rows if r["task"]["group"] == g]
        # A group runs in runs of at most GROUP_RUN tasks, one task after another on one
        # process (a run's last tasks may go to a process that has nothing else left).
        for k in range(0, len(mine), GROUP_RUN):
            run = mine[k : k + GROUP_RUN]
            pids = [r["pid"] for r in run]
            # Each process's share of a run is one block of it (the owner's first, a
            # taker's last), run one task after another.
            for pid in set(pids):
                at = [i for i, p in enumerate(pids) if p == pid]
                assert at == list(range(at[0], at[0] + len(at)))
                nth = [run[i]["nth"] for i in at]
                assert sorted(nth) == list(range(min(nth), min(nth) + len(nth)))
            if workers == 0:
                assert len(set(pids)) == 1
    # Seeds and draws are those of the ungrouped sweep.
    plain = run_sweep(tasks, DRAWS, tmp_path / "p.jsonl", seed=4, workers=0, progress=False)
    assert [r["seed"] for r in report.rows] == [r["seed"] for r in plain.rows]
    assert [r["result"]["draws"] for r in report.rows] == [r["draws"] for r in plain.results]


def test_dispatch_keeps_runs_on_a_worker_and_shares_the_last_ones() -> None:
    def jobs(name: str, k: int) -> list[tuple[dict[str, Any], int]]:
        return [({"task_id": f"{name}{i}"}, i) for i in range(k)]

    def ids(job: tuple[dict[str, Any], int] | None) -> str | None:
        return None if job is None else job[0]["task_id"]

    d = _Dispatch([jobs("a", 3), jobs("b", 2), jobs("c", 4)], 2)
    # Each worker takes a whole run before the next one; then an idle worker takes over the
    # last jobs of the other's run; then nothing is left.
    got = [ids(d.next_job(w)) for w in (0, 1, 0, 1, 1, 0, 1, 0, 0, 0, 1)]
    assert got == ["a0", "b0", "a1", "b1", "c0", "a2", "c1", "c3", "c2", None, None]


def test_dispatch_keeps_the_last_jobs_for_the_workers_that_finish_first() -> None:
    def jobs(name: str, k: int) -> list[tuple[dict[str, Any], int]]:
        return [({"task_id": f"{name}{i}"}, i) for i in range(k)]

    def ids(job: tuple[dict[str, Any], int] | None) -> str | None:
        return None if job is None else job[0]["task_id"]

    # Three single jobs on two workers (Table 2's chains): the third is not queued behind
    # the first on a busy worker, but waits for whichever worker is idle first.
    d = _Dispatch([jobs("a", 1), jobs("b", 1), jobs("c", 1)], 2)
    assert [ids(d.next_job(0)), ids(d.next_job(1))] == ["a0", "b0"]
    assert ids(d.next_job(0, busy=True)) is None
    assert ids(d.next_job(1, busy=True)) is None
    assert [ids(d.next_job(1)), ids(d.next_job(0))] == ["c0", None]
    # While enough jobs are left a busy worker takes one ahead; its own run's always.
    d = _Dispatch([jobs("a", 2), jobs("b", 1), jobs("c", 1), jobs("e", 1)], 2)
    assert [ids(d.next_job(0)), ids(d.next_job(0, busy=True))] == ["a0", "a1"]
    assert [ids(d.next_job(1)), ids(d.next_job(1, busy=True))] == ["b0", "c0"]
    assert ids(d.next_job(1, busy=True)) is None
    assert [ids(d.next_job(0)), ids(d.next_job(1))] == ["e0", None]


def test_failed_sweep_resumes_with_one_row_per_task(tmp_path: Path) -> None:
    marker = tmp_path / "failed-once"
    tasks = [{**t, "fail_on": "d005", "marker": str(marker)} for t in draw_tasks(12)]
    path = tmp_path / "r.jsonl"
    with pytest.raises(SweepError, match="d005"):
        run_sweep(tasks, flaky, path, seed=2, workers=2, progress=False)
    first = file_ids(path)
    assert "d005" not in first
    assert len(first) == len(set(first)) < len(tasks)
    report = run_sweep(tasks, flaky, path, seed=2, workers=2, progress=False)
    assert report.n_skipped == len(first)
    assert report.n_ran == len(tasks) - len(first)
    ids = file_ids(path)
    assert sorted(ids) == [t["task_id"] for t in tasks]  # exactly one row per task
    clean = run_sweep(tasks, flaky, tmp_path / "clean.jsonl", seed=2, workers=0, progress=False)
    assert report.results == clean.results


def test_max_tasks_stops_and_the_next_call_finishes(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    part = run_sweep(draw_tasks(7), DRAWS, path, seed=0, workers=0, max_tasks=3, progress=False)
    assert (part.n_ran, part.complete) == (3, False)
    rest = run_sweep(draw_tasks(7), DRAWS, path, seed=0, workers=0, progress=False)
    assert (rest.n_skipped, rest.n_ran, rest.complete) == (3, 4, True)
    again = run_sweep(draw_tasks(7), DRAWS, path, seed=0, workers=0, progress=False)
    assert again.n_ran == 0
    assert sorted(file_ids(path)) == [t["task_id"] for t in draw_tasks(7)]


def test_killed_sweep_resumes(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    code = (
        "import sys; from prehension.sweep import run_sweep\n"
        "from test_sweep import draw_tasks\n"
        f"run_sweep(draw_tasks(40), 'test_sweep:slow_draws', {str(path)!r}, seed=4, workers=0,"
        " progress=False)\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS_DIR), *sys.path])}
    proc = subprocess.Popen([sys.executable, "-c", code], env=env)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if path.exists() and len(path.read_bytes().splitlines()) >= 5:
                break
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    done = file_ids(path)
    assert 5 <= len(done) < 40
    report = run_sweep(draw_tasks(40), slow_draws, path, seed=4, workers=0, progress=False)
    assert report.n_skipped == len(done)
    assert sorted(file_ids(path)) == [t["task_id"] for t in draw_tasks(40)]


def test_truncated_last_line_is_dropped_and_rerun(tmp_path: Path) -> None:
    tasks = draw_tasks(5)
    path = tmp_path / "r.jsonl"
    full = run_sweep(tasks, DRAWS, path, seed=9, workers=0, progress=False)
    lines = path.read_text().splitlines(keepends=True)
    cut = lines[-1][: len(lines[-1]) // 2]  # a crash in the middle of the last write
    path.write_text("".join(lines[:-1]) + cut)
    assert len(load_results(path)) == 4  # tolerated when reading
    report = run_sweep(tasks, DRAWS, path, seed=9, workers=0, progress=False)
    assert (report.n_skipped, report.n_ran) == (4, 1)
    assert report.results == full.results
    assert sorted(file_ids(path)) == [t["task_id"] for t in tasks]


def test_corrupt_line_in_the_middle_is_an_error(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    run_sweep(draw_tasks(3), DRAWS, path, seed=0, workers=0, progress=False)
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], "{not json", *lines[1:]]) + "\n")
    with pytest.raises(InvalidInputError, match="line 2"):
        load_results(path)


@pytest.mark.parametrize(("n_workers", "processes"), [(2, True), (1, False)])
def test_dask_local_cluster(tmp_path: Path, n_workers: int, processes: bool) -> None:
    distributed = pytest.importorskip("distributed")
    tasks = scene_tasks(4)
    local = run_sweep(tasks, SCENE, tmp_path / "local.jsonl", seed=3, workers=0, progress=False)
    with distributed.LocalCluster(
        n_workers=n_workers,
        processes=processes,
        threads_per_worker=1,
        dashboard_address=None,
    ) as cluster:
        path = tmp_path / "dask.jsonl"
        part = run_sweep(
            tasks,
            SCENE,
            path,
            seed=3,
            dask_address=cluster.scheduler_address,
            max_tasks=2,
            progress=False,
        )
        assert part.n_ran == 2
        report = run_sweep(
            tasks, SCENE, path, seed=3, dask_address=cluster.scheduler_address, progress=False
        )
    assert (report.n_skipped, report.n_ran) == (2, 2)
    assert report.results == local.results
    assert sorted(file_ids(path)) == [t["task_id"] for t in tasks]


def test_recorded_failures_and_load_order(tmp_path: Path) -> None:
    marker = tmp_path / "m"
    tasks = [{**t, "fail_on": "d001", "marker": str(marker)} for t in draw_tasks(4)]
    report = run_sweep(
        tasks, flaky, tmp_path / "r.jsonl", seed=0, workers=2, on_error="record", progress=False
    )
    assert report.n_failed == 1
    failed = [r for r in report.rows if r["error"] is not None]
    assert [r["task_id"] for r in failed] == ["d001"]
    assert "planned failure" in failed[0]["error"] and failed[0]["result"] is None
    assert [r["index"] for r in load_results(tmp_path / "r.jsonl")] == [0, 1, 2, 3]
    assert [r["task_id"] for r in load_results(tmp_path / "r.jsonl", tasks[::-1])] == [
        "d003",
        "d002",
        "d001",
        "d000",
    ]


def test_a_file_from_another_sweep_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "r.jsonl"
    run_sweep(draw_tasks(3), DRAWS, path, seed=1, workers=0, progress=False)
    with pytest.raises(InvalidInputError, match="seed"):
        run_sweep(draw_tasks(3), DRAWS, path, seed=2, workers=0, progress=False)
    changed = [{**t, "n": 5} for t in draw_tasks(3)]
    with pytest.raises(InvalidInputError, match="tasks"):
        run_sweep(changed, DRAWS, path, seed=1, workers=0, progress=False)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"tasks": [{"n": 1}]}, "tasks[0].task_id"),
        ({"tasks": [{"task_id": "a"}, {"task_id": "a"}]}, "tasks[1].task_id"),
        ({"tasks": [{"task_id": "a", "x": object()}]}, "tasks[0]"),
        ({"fn": lambda t, s: {}}, "fn"),
        ({"fn": "prehension.sweep:no_such_function"}, "fn"),
        ({"fn": "no_such_module_xyz:f"}, "fn"),
        ({"workers": -1}, "workers"),
        ({"seed": -3}, "seed"),
        ({"max_tasks": -1}, "max_tasks"),
        ({"on_error": "ignore"}, "on_error"),
    ],
)
def test_bad_input_names_the_field(tmp_path: Path, kwargs: dict[str, Any], field: str) -> None:
    args: dict[str, Any] = {"tasks": draw_tasks(2), "fn": DRAWS, "results": tmp_path / "r.jsonl"}
    args.update(kwargs)
    with pytest.raises(InvalidInputError) as info:
        run_sweep(args.pop("tasks"), args.pop("fn"), args.pop("results"), progress=False, **args)
    assert info.value.field == field


def test_function_reference() -> None:
    assert function_reference(draw_numbers) == DRAWS
    assert function_reference(DRAWS) == DRAWS


def test_dask_failure_stops_and_resumes(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    marker = tmp_path / "failed-once"
    tasks = [{**t, "fail_on": "d002", "marker": str(marker)} for t in draw_tasks(6)]
    path = tmp_path / "r.jsonl"
    # Threads in this process: the workers import this test module like the test does.
    with distributed.LocalCluster(
        n_workers=1, processes=False, threads_per_worker=2, dashboard_address=None
    ) as cluster:
        with pytest.raises(SweepError, match="planned failure"):
            run_sweep(
                tasks, flaky, path, seed=0, dask_address=cluster.scheduler_address, progress=False
            )
        assert "d002" not in file_ids(path)
        report = run_sweep(
            tasks, flaky, path, seed=0, dask_address=cluster.scheduler_address, progress=False
        )
    assert report.complete
    assert sorted(file_ids(path)) == [t["task_id"] for t in tasks]


# -- results files over random damage (hypothesis) -----------------------------------------


def _no_nan(obj: Any) -> bool:
    if isinstance(obj, float):
        return not math.isnan(obj)
    if isinstance(obj, dict):
        return all(_no_nan(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_no_nan(v) for v in obj)
    return True


def non_finite_numbers(task: dict[str, Any], seed: int) -> dict[str, Any]:
    """A task function whose results hold NaN and infinities (a failed measure, say)."""
    return {"value": float(task["x"]), "nan": math.nan, "list": [1.0, math.inf, -math.inf]}


_DAMAGE = st.sampled_from(["truncate", "garbage_line", "nan_literal", "bad_index", "not_a_row"])


@settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(damage=_DAMAGE, where=st.floats(0.0, 1.0), junk=st.binary(min_size=1, max_size=12))
def test_damaged_results_files_load_without_nan_or_raise_naming_results(
    tmp_path_factory: pytest.TempPathFactory, damage: str, where: float, junk: bytes
) -> None:
    tmp = tmp_path_factory.mktemp("sweep")
    tasks = draw_tasks(5)
    clean = run_sweep(tasks, DRAWS, tmp / "clean.jsonl", seed=3, workers=0, progress=False)
    path = tmp / "damaged.jsonl"
    data = (tmp / "clean.jsonl").read_bytes()
    lines = data.split(b"\n")[:-1]
    k = min(int(where * len(lines)), len(lines) - 1)
    if damage == "truncate":
        data = data[: int(where * len(data))]
    elif damage == "garbage_line":
        data = b"\n".join([*lines[:k], junk.replace(b"\n", b" "), *lines[k:]]) + b"\n"
    elif damage == "nan_literal":
        lines[k] = lines[k].replace(b'"sum":', b'"sum":NaN,"was":')
        data = b"\n".join(lines) + b"\n"
    elif damage == "bad_index":
        row = json.loads(lines[k])
        row["index"] = "first"
        lines[k] = json.dumps(row).encode()
        data = b"\n".join(lines) + b"\n"
    else:
        lines[k] = b'{"no_task_id": 1}'
        data = b"\n".join(lines) + b"\n"
    path.write_bytes(data)
    try:
        rows = load_results(path)
    except InvalidInputError as exc:
        assert exc.field == "results", exc
    else:
        assert all(_no_nan(r) for r in rows)
    try:
        again = run_sweep(tasks, DRAWS, path, seed=3, workers=0, progress=False)
    except InvalidInputError as exc:
        assert exc.field == "results", exc
        assert damage in ("garbage_line", "not_a_row", "truncate"), damage
        return
    assert again.complete and all(_no_nan(r) for r in again.rows)
    if damage != "nan_literal":  # a damaged row of ours is rerun or kept as written
        assert again.results == clean.results


def test_non_finite_results_are_written_as_null(tmp_path: Path) -> None:
    tasks = [{"task_id": "a", "x": 1.5}, {"task_id": "b", "x": -2.0}]
    report = run_sweep(tasks, non_finite_numbers, tmp_path / "r.jsonl", workers=0, progress=False)
    assert report.results[0] == {"value": 1.5, "nan": None, "list": [1.0, None, None]}

    def strict(text: str) -> Any:
        raise AssertionError(f"non-standard JSON constant {text}")

    for line in (tmp_path / "r.jsonl").read_text().splitlines():
        json.loads(line, parse_constant=strict)  # strict JSON: no NaN, no Infinity
    assert load_results(tmp_path / "r.jsonl")[1]["result"]["value"] == -2.0
