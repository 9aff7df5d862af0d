"""Sweeps over a ``dask.distributed`` cluster.

The run numbers of a study are split into chunks, each run by a worker
in the Rust engine. By default there is one chunk per worker thread, and
the chunks keep together the runs that share axis runs
(``_pneuma.sweep_plan``: on the 6,561 grid, those of one gain and load),
since each chunk shares only its own axis runs (a cache of the chunk's,
planned for its runs). The study travels as its TOML text (a few kB) and
each worker parses it once (a broadcast ``client.scatter`` costs more
than the text); a chunk's records come back packed as bytes (every number
as its bits, no text), and the client gathers them in run order straight
into the Rust analysis (the runs.csv columns filled on a second thread
beside it), so the result equals ``pneuma.sweep(study)`` on one machine.

The default chunks (one per worker thread: the scheduler has nothing to
balance) are not tasks: each worker is sent its own in a ``client.run``
and they come back in its reply (``run_direct``). A task and its gather cost about 10 ms of
messages more (submit, task-finished, key-in-memory, gather through the
scheduler). Each chunk still runs on a thread of its worker's task
executor, and a chunk whose worker fails or left is run again as a task.
Chunks of a given ``chunk_size`` are tasks, balanced by the scheduler.

dask is optional: ``pip install 'pneuma[distributed]'``.
"""

from __future__ import annotations

import asyncio
import math
from collections import OrderedDict
from typing import Any, Callable, List, Optional, Sequence, Tuple

from . import _pneuma
from ._pneuma import Study, SweepResult

__all__ = [
    "sweep",
    "chunks",
    "run_chunk",
    "run_direct",
    "run_tasks",
    "sensitivity",
    "sensitivity_chunk",
    "optimize",
    "optimize_chunk",
]

#: Chunks per worker thread when ``chunk_size`` is not given. One: with
#: two, the scheduler gave each one-thread worker two of the four tasks at
#: once (so they did not even out the workers), and each task costs its
#: own trip and its own axis cache.
CHUNKS_PER_THREAD = 1


def chunks(runs: Sequence[int], chunk_size: int) -> List[List[int]]:
    """Splits run numbers into consecutive chunks of at most ``chunk_size``."""
    if chunk_size < 1:
        raise ValueError("chunk_size must be at least 1")
    runs = list(runs)
    return [runs[i : i + chunk_size] for i in range(0, len(runs), chunk_size)]


#: Studies a worker keeps parsed, most recently used last (parsing a large
#: grid's study takes milliseconds; its text is what travels).
_PARSED: "OrderedDict[Tuple[str, str], Study]" = OrderedDict()
_PARSED_KEEP = 4


def _remembered(memo: "OrderedDict[Any, Any]", key: Any, make: Callable[[], Any]) -> Any:
    """``memo[key]``, made by ``make()`` the first time; the ``_PARSED_KEEP``
    most recently used keys are kept."""
    value = memo.get(key)
    if value is None:
        value = make()
        memo[key] = value
        while len(memo) > _PARSED_KEEP:
            memo.popitem(last=False)
    else:
        memo.move_to_end(key)
    return value


def _parsed(study_toml: str, study_dir: str) -> Study:
    """The study of this text and folder, parsed once per worker process."""
    key = (study_toml, study_dir)
    return _remembered(_PARSED, key, lambda: Study.from_toml_text(study_toml, study_dir))


def run_chunk(
    study_toml: str,
    study_dir: str,
    runs: List[int],
    threads: Optional[int] = None,
    reuse: bool = True,
) -> bytes:
    """Worker side: runs ``runs`` of the study (parsed once per worker);
    returns their records packed as bytes (``_pneuma.finish_packed`` reads
    them)."""
    return _pneuma.run_chunk_packed(_parsed(study_toml, study_dir), runs, threads, reuse)


#: Plans made on the client, most recently used last: a plan depends only
#: on the study and the number of chunks, and takes milliseconds on a
#: large grid (each run's levels), so a repeated sweep plans once.
_PLANS: "OrderedDict[Tuple[str, str, int], List[List[int]]]" = OrderedDict()


def _plan(study: Study, parts: int) -> List[List[int]]:
    """``_pneuma.sweep_plan(study, parts)``, made once per study and count."""
    key = (study.toml, str(study.dir), parts)
    plan = _remembered(_PLANS, key, lambda: _pneuma.sweep_plan(study, parts))
    return [list(part) for part in plan]


def default_chunks(
    study: Study, client: Any, nthreads: Optional[dict] = None
) -> List[List[int]]:
    """``CHUNKS_PER_THREAD`` chunks for every worker thread of ``client``
    (``nthreads`` as ``client.nthreads()``, asked when not given), each in
    run order, those runs together that share axis runs."""
    if nthreads is None:
        nthreads = client.nthreads()
    threads = sum(nthreads.values()) or 1
    return _plan(study, CHUNKS_PER_THREAD * threads)


def default_chunk_size(runs: int, client: Any) -> int:
    """``CHUNKS_PER_THREAD`` chunks for every worker thread of ``client``."""
    threads = sum(client.nthreads().values()) or 1
    return max(1, math.ceil(runs / (CHUNKS_PER_THREAD * threads)))


def sweep(
    study: Study,
    client: Any,
    chunk_size: Optional[int] = None,
    *,
    threads_per_task: Optional[int] = None,
    check_full: bool = False,
    reuse: bool = True,
) -> SweepResult:
    """Runs ``study`` on the workers of ``client`` (a ``dask.distributed.Client``)
    in chunks of ``chunk_size`` consecutive runs, as tasks (default:
    ``default_chunks``, one per worker thread, sent straight to the
    workers by ``run_direct``) and analyses the gathered runs.

    ``threads_per_task`` sizes each task's rayon pool (default: all cores of
    the worker). ``reuse=False`` simulates every axis in full (as
    ``pneuma.sweep(..., reuse=False)``; the same results). The confirmation
    run (and the full grid, when asked) run on the client, as in a local
    sweep.
    """
    if not isinstance(study, Study):
        raise TypeError("study must be a pneuma.Study")
    args = (study.toml, str(study.dir))
    if chunk_size is None:
        # One question to the scheduler (a round trip) for both.
        nthreads = client.nthreads()
        parts = default_chunks(study, client, nthreads)
        packed = run_direct(client, parts, args, threads_per_task, reuse, nthreads=nthreads)
    else:
        parts = chunks(study.run_numbers, chunk_size)
        packed = run_tasks(client, parts, args, threads_per_task, reuse)
    # Each chunk is in run order; finish_packed merges them.
    return _pneuma.finish_packed(study, packed, None, check_full, reuse)


def run_tasks(
    client: Any,
    parts: List[List[int]],
    args: Tuple[Any, ...],
    threads: Optional[int],
    reuse: bool,
    chunk: Callable[..., Any] = run_chunk,
) -> List[Any]:
    """``chunk(*args, part, threads, reuse)`` of every part as dask tasks,
    their results in the order of ``parts``."""
    n = len(parts)
    # One message to the scheduler for every chunk (each submit is its own
    # message, and the client sends at most one every 10 ms, so a second
    # chunk started that much later); the scheduler gives each idle worker
    # thread one.
    columns = [[a] * n for a in args]
    futures = client.map(chunk, *columns, parts, [threads] * n, [reuse] * n, pure=False)
    return client.gather(futures)


def run_direct(
    client: Any,
    parts: List[List[int]],
    args: Tuple[Any, ...],
    threads: Optional[int],
    reuse: bool,
    chunk: Callable[..., Any] = run_chunk,
    nthreads: Optional[dict] = None,
) -> List[Any]:
    """``run_tasks``'s results, the parts dealt to the worker threads in
    turn (the first part to the first thread of the first worker, ...;
    ``nthreads`` as ``client.nthreads()``, asked when not given), each
    worker's sent to it in a ``client.run`` of its own, all at once: no
    task, no gather. A part whose worker fails
    (or is gone) is run again by ``run_tasks``, so an error of the chunk
    itself is raised from there."""
    if nthreads is None:
        nthreads = client.nthreads()
    slots = [w for w, n in nthreads.items() for _ in range(n)]
    if not slots:
        return run_tasks(client, parts, args, threads, reuse, chunk)
    dealt: "OrderedDict[str, List[int]]" = OrderedDict()
    for i in range(len(parts)):
        dealt.setdefault(slots[i % len(slots)], []).append(i)
    mine = {w: [parts[i] for i in ix] for w, ix in dealt.items()}
    replies = client.sync(_ask_each, client, mine, (chunk, args, threads, reuse))
    results: List[Any] = [None] * len(parts)
    again = []
    for w, ix in dealt.items():
        reply = replies.get(w)
        if isinstance(reply, list) and len(reply) == len(ix):
            for i, result in zip(ix, reply):
                results[i] = result
        else:
            again.extend(ix)
    if again:
        redone = run_tasks(client, [parts[i] for i in again], args, threads, reuse, chunk)
        for i, result in zip(again, redone):
            results[i] = result
    return results


async def _ask_each(client: Any, mine: dict, how: Tuple[Any, ...]) -> dict:
    """Each worker's reply to ``_run_here`` of its own parts (``mine``:
    its parts by worker, each worker sent only its own), asked at once
    through ``client.run`` on the client's event loop: its results, or the
    exception."""
    chunk, args, threads, reuse = how

    async def ask(worker: str, parts: List[List[int]]) -> Any:
        replies = await client.run(
            _run_here,
            *(chunk, args, parts, threads, reuse),
            workers=[worker],
            on_error="return",
            asynchronous=True,
        )
        return replies.get(worker)

    return dict(zip(mine, await asyncio.gather(*(ask(w, p) for w, p in mine.items()))))


async def _run_here(
    chunk: Callable[..., Any],
    args: Tuple[Any, ...],
    parts: List[List[int]],
    threads: Optional[int],
    reuse: bool,
    dask_worker: Any = None,
) -> List[Any]:
    """Worker side of ``run_direct``: ``chunk`` of each of ``parts``, each
    on a thread of the worker's task executor (as a task would run; the
    event loop stays free), their results in order."""
    loop = asyncio.get_running_loop()
    executor = dask_worker.executors["default"]
    return await asyncio.gather(
        *(loop.run_in_executor(executor, chunk, *args, part, threads, reuse) for part in parts)
    )


def sensitivity_chunk(
    text: str, rows: List[int], threads: Optional[int] = None
) -> List[List[str]]:
    """Worker side: simulates rows ``rows`` (0-based) of a SENS file's text;
    returns their samples.csv cells."""
    return _pneuma.sensitivity_rows(text, rows, threads)


def sensitivity(
    path: Any,
    client: Any,
    chunk_size: int = 256,
    *,
    threads_per_task: Optional[int] = None,
) -> dict:
    """Runs the sample of the SENS file at ``path`` on the workers of
    ``client`` in chunks of ``chunk_size`` rows and analyses the gathered
    rows on the client; the result equals ``pneuma.sensitivity(path)``
    (the rows are checked against the file's seed)."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    parts = chunks(range(_pneuma.sensitivity_size(text)), chunk_size)
    futures = [
        client.submit(sensitivity_chunk, text, part, threads_per_task, pure=False)
        for part in parts
    ]
    rows = [row for chunk_rows in client.gather(futures) for row in chunk_rows]
    return _pneuma.sensitivity_finish(text, rows)


def optimize_chunk(
    text: str, indices: List[int], threads: Optional[int] = None
) -> List[List[str]]:
    """Worker side: simulates the global-stage evaluations ``indices``
    (0-based) of a search's TOML text; returns their evaluations.csv cells."""
    return _pneuma.optimize_global_rows(text, indices, threads)


def optimize(
    search: Any,
    client: Any,
    out: Any,
    chunk_size: int = 256,
    *,
    threads: Optional[int] = None,
    threads_per_task: Optional[int] = None,
) -> Any:
    """Runs the global (Sobol) stage of a search (a path or a dict) on the
    workers of ``client`` in chunks of ``chunk_size`` evaluations, writes
    its rows to ``out``/evaluations.csv, and finishes the search locally as
    a resume of that log: each stored row is checked against the point the
    search makes there, and the files in ``out`` equal those of
    ``pneuma.optimize(search, out=out)`` (and ``pneuma optimize --out``)."""
    from . import optimize as local_optimize

    text = _pneuma.optimize_text(search)
    parts = chunks(range(_pneuma.optimize_global_size(text)), chunk_size)
    futures = [
        client.submit(optimize_chunk, text, part, threads_per_task, pure=False)
        for part in parts
    ]
    rows = [row for chunk_rows in client.gather(futures) for row in chunk_rows]
    _pneuma.optimize_seed(search, out, rows)
    return local_optimize(search, threads=threads, out=out, resume=True)
