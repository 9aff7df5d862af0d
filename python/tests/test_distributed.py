import math

import numpy as np
import pytest

import pneuma

distributed = pytest.importorskip("dask.distributed")
import pneuma.distributed as pd_  # noqa: E402


def test_chunks():
    assert pd_.chunks([1, 2, 3, 4, 5], 2) == [[1, 2], [3, 4], [5]]
    with pytest.raises(ValueError):
        pd_.chunks([1], 0)


def assert_same_runs(a, b):
    """Every column of two sweeps' runs tables equal bit for bit: numbers
    by their bytes (so -0.0 and 0.0, or two NaN payloads, differ), text
    cell by cell, and the runs.csv text rows too."""
    assert a.columns == b.columns
    for name in a.columns:
        x, y = a.runs[name], b.runs[name]
        assert type(x) is type(y), name
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, name
            assert x.tobytes() == y.tobytes(), name
        else:
            assert x == y, name
    assert a.rows == b.rows


def test_local_cluster_equals_local_sweep(root, dask_client):
    study = pneuma.Study.from_toml(root / "studies" / "l9.toml")
    local = pneuma.sweep(study)
    res = pd_.sweep(study, dask_client, chunk_size=2, threads_per_task=1)
    assert_same_runs(res, local)
    assert res.analysis == local.analysis
    # The default chunk size, and reuse off on both sides.
    plain = pneuma.sweep(study, reuse=False)
    assert_same_runs(plain, local)
    off = pd_.sweep(study, dask_client, threads_per_task=1, reuse=False)
    assert_same_runs(off, local)
    assert off.analysis == local.analysis


def test_full_grid_check_is_the_same_with_and_without_reuse(root):
    study = pneuma.Study.from_toml(root / "studies" / "l9.toml")
    on = pneuma.sweep(study, check_full=True)
    off = pneuma.sweep(study, check_full=True, reuse=False)
    assert on.analysis["full_check"]["runs"] == 81
    assert on.analysis == off.analysis


def test_a_worker_parses_a_study_once(root):
    study = pneuma.Study.from_toml(root / "studies" / "l9.toml")
    text, folder = study.toml, str(study.dir)
    first = pd_._parsed(text, folder)
    assert pd_._parsed(text, folder) is first
    packed = pd_.run_chunk(text, folder, list(range(1, 10)))
    assert_same_runs(pneuma._pneuma.finish_packed(study, [packed]), pneuma.sweep(study))


def test_default_chunk_size_gives_one_chunk_per_worker_thread(dask_client):
    threads = sum(dask_client.nthreads().values())
    assert threads == 2
    assert pd_.default_chunk_size(6561, dask_client) == math.ceil(6561 / 2)
    assert pd_.default_chunk_size(3, dask_client) == 2


#: A full factorial with a factor on each axis and the load on both.
GRID = """
[study]
name = "grid"
design = "full-factorial"
profile = "paper"
t_end = 0.05
[[factor]]
name = "A"
parameters = "cylinder_a.stroke"
levels = [0.1, 0.2, 0.3]
[[factor]]
name = "M"
parameters = "load_mass"
levels = [1.5, 3.0]
[[factor]]
name = "B"
parameters = "cylinder_b.stroke"
levels = [0.1, 0.2]
"""


def test_default_chunks_keep_a_shared_level_together_and_gather_in_any_order(
    tmp_path, dask_client
):
    study = pneuma.Study.from_toml_text(GRID, str(tmp_path))
    parts = pd_.default_chunks(study, dask_client)
    # Two load levels (run r has level (r - 1) // 2 % 2), 12 runs, a chunk
    # for each of the two worker threads.
    load = lambda r: (r - 1) // 2 % 2  # noqa: E731
    assert parts == [[1, 2, 5, 6, 9, 10], [3, 4, 7, 8, 11, 12]]
    assert all(len({load(r) for r in p}) == 1 for p in parts)
    # The plan is made once; a caller changing its copy changes nothing.
    parts[0].append(99)
    assert pd_.default_chunks(study, dask_client)[0] == [1, 2, 5, 6, 9, 10]
    assert pneuma._pneuma.sweep_plan(study, 4) == [
        [1, 2, 5, 6, 9, 10][i : i + 3] for i in (0, 3)
    ] + [[3, 4, 7, 8, 11, 12][i : i + 3] for i in (0, 3)]
    # Chunks of several groups are in run order too, and merge back.
    parts = pneuma._pneuma.sweep_plan(study, 3)
    assert parts == [[1, 2, 5, 6], [3, 4, 9, 10], [7, 8, 11, 12]]
    packed = [pneuma._pneuma.run_chunk_packed(study, p, 1) for p in parts]
    merged = pneuma._pneuma.finish_packed(study, packed[::-1])
    assert_same_runs(merged, pneuma.sweep(study))
    assert_same_runs(pd_.sweep(study, dask_client), merged)


def test_packed_chunks_must_cover_every_run_in_order(root):
    study = pneuma.Study.from_toml(root / "studies" / "l9.toml")
    first = pneuma._pneuma.run_chunk_packed(study, [1, 2])
    rest = pneuma._pneuma.run_chunk_packed(study, list(range(3, 10)))
    whole = pneuma._pneuma.finish_packed(study, [first, rest])
    assert_same_runs(whole, pneuma.sweep(study))
    with pytest.raises(pneuma.ConfigError, match="missing"):
        pneuma._pneuma.finish_packed(study, [first])
    with pytest.raises(pneuma.ConfigError, match="run order"):
        pneuma._pneuma.finish_packed(study, [first, first, rest])
    with pytest.raises(pneuma.ConfigError, match="packed chunk"):
        pneuma._pneuma.finish_packed(study, [b"\x07\x01"])




def direct_chunks_come_back_in_order_and_a_lost_worker_s_run_as_tasks(root, client, monkeypatch):
    study = pneuma.Study.from_toml(root / "studies" / "l9.toml")
    args = (study.toml, str(study.dir))
    # More parts than worker threads: dealt in turns, results in order.
    parts = [[1, 2], [3], [4, 5, 6], [7], [8, 9]]
    expected = [pd_.run_chunk(*args, p, 1) for p in parts]
    tasks = []
    run_tasks = pd_.run_tasks

    def counted(client, parts, *rest):
        tasks.append(parts)
        return run_tasks(client, parts, *rest)

    monkeypatch.setattr(pd_, "run_tasks", counted)
    assert pd_.run_direct(client, parts, args, 1, True) == expected
    assert tasks == []
    # A worker that is not there (its reply is an error): its parts (the
    # first and the fourth) run as tasks on the others, in their places.
    threads = dict(client.nthreads())
    gone = {"nowhere://127.0.0.1:9": 1, **threads}
    with monkeypatch.context() as m:
        m.setattr(client, "nthreads", lambda: gone)
        assert pd_.run_direct(client, parts, args, 1, True) == expected
        assert tasks == [[[1, 2], [7]]]
        res = pd_.sweep(study, client, threads_per_task=1)
    assert_same_runs(res, pneuma.sweep(study))
    # An error of the chunk itself is raised (from its task).
    with pytest.raises(pneuma.ConfigError):
        pd_.run_direct(client, [[1], [99]], args, 1, True)


def test_direct_chunks_through_the_scheduler(root, dask_client, monkeypatch):
    assert not dask_client.direct_to_workers
    direct_chunks_come_back_in_order_and_a_lost_worker_s_run_as_tasks(
        root, dask_client, monkeypatch
    )


def test_direct_chunks_from_a_direct_to_workers_client(root, dask_client, monkeypatch):
    with distributed.Client(dask_client.scheduler.address, direct_to_workers=True) as client:
        direct_chunks_come_back_in_order_and_a_lost_worker_s_run_as_tasks(
            root, client, monkeypatch
        )
