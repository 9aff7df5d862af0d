#!/usr/bin/env python3
"""A study swept on a dask LocalCluster against the same study swept locally.

Both sides run in this one script, interleaved, on warm processes (the
cluster is started and every worker has imported pneuma before anything is
timed):

* local: ``pneuma.sweep(study, threads=2)`` (rayon, 2 threads);
* dask: ``pneuma.distributed.sweep(study, client, chunk_size)`` on a
  ``LocalCluster(n_workers=2, threads_per_worker=1, processes=True)``,
  each chunk on one rayon thread (``threads_per_task=1``); the chunks are
  the default (``pneuma.distributed.default_chunks``: one per worker
  thread, the runs that share axis runs together, sent to the workers by
  ``run_direct``, not as tasks) unless a chunk size (consecutive runs,
  as tasks) is given.

``--no-reuse`` turns the sharing of identical axis runs off on both sides.

It checks that both give the same runs table, bit for bit, and prints the
median wall times, their ratio and the median of the ratios of each pair
(a local sweep and the dask sweep after it).

``--parts`` then times the parts of the dask sweep, as the sweep does them
but one by one (medians over the repeats, in ms from the send): the
client's plan, each chunk's start, wall and CPU time on its
worker, the bytes that come back, the gather and the client's finish;
beside them the local sweep's wall and CPU time (every thread).

``--vs-tasks`` also times the default chunks sent as tasks and gathered
(``run_tasks``, the way before ``run_direct``) in the same loop;
``--tasks`` makes ``--parts`` time that way.

    python benches/dask_sweep.py [studies/grid-6561.toml] [--repeats 5] [--chunk-size N] [--no-reuse] [--parts [--tasks]] [--vs-tasks]
"""

import argparse
import os
import statistics
import time

import pneuma
import pneuma.distributed
from dask.distributed import Client, LocalCluster

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def timed_chunk(text, folder, runs, threads, reuse):
    """A worker's ``run_chunk`` with its start (perf_counter: one clock for
    every process of the machine), wall and CPU time."""
    start, cpu = time.perf_counter(), time.process_time()
    packed = pneuma.distributed.run_chunk(text, folder, runs, threads, reuse)
    return packed, start, time.perf_counter() - start, time.process_time() - cpu


def tasks_sweep(study, client, reuse):
    """``pneuma.distributed.sweep`` with the default chunks as tasks
    (``run_tasks``: submit, then gather through the scheduler)."""
    from pneuma import _pneuma

    chunks = pneuma.distributed.default_chunks(study, client)
    packed = pneuma.distributed.run_tasks(
        client, chunks, (study.toml, str(study.dir)), 1, reuse)
    return _pneuma.finish_packed(study, packed, None, False, reuse)


def parts(study, client, args, reuse):
    """The parts of a dask sweep (see the module doc), medians over the repeats."""
    from pneuma import _pneuma

    rows = []
    for _ in range(args.repeats):
        t, cpu = time.perf_counter(), time.process_time()
        pneuma.sweep(study, threads=2, reuse=reuse)
        row = {"local sweep wall": time.perf_counter() - t,
               "local sweep CPU": time.process_time() - cpu}
        t0 = time.perf_counter()
        nthreads = client.nthreads()
        if args.chunk_size is None:
            chunks = pneuma.distributed.default_chunks(study, client, nthreads)
        else:
            chunks = pneuma.distributed.chunks(study.run_numbers, args.chunk_size)
        t1 = time.perf_counter()
        # The sweep's own way (run_direct for the default chunks), but
        # timing each chunk on its worker.
        how = (client, chunks, (study.toml, str(study.dir)), 1, reuse, timed_chunk)
        if args.chunk_size or args.tasks:
            done = pneuma.distributed.run_tasks(*how)
        else:
            done = pneuma.distributed.run_direct(*how, nthreads=nthreads)
        t3 = time.perf_counter()
        packed = [d[0] for d in done]
        _pneuma.finish_packed(study, packed, None, False, reuse)
        t4 = time.perf_counter()
        row.update({
            "plan": t1 - t0,
            "first chunk start": min(d[1] for d in done) - t1,
            "last chunk start": max(d[1] for d in done) - t1,
            "chunk wall (longest)": max(d[2] for d in done),
            "chunk CPU (sum)": sum(d[3] for d in done),
            "last chunk end": max(d[1] + d[2] for d in done) - t1,
            "gathered": t3 - t1, "finish": t4 - t3, "dask sweep": t4 - t0,
            "kB back": sum(len(p) for p in packed) / 1e6})
        rows.append(row)
    print(f"parts of the dask sweep ({len(chunks)} chunks), medians in ms:")
    for k in rows[0]:
        print(f"  {k:22s} {statistics.median(r[k] for r in rows) * 1e3:9.1f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study", nargs="?", default=os.path.join(ROOT, "studies", "grid-6561.toml"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--chunk-size", type=int, default=None)
    ap.add_argument("--no-reuse", action="store_true")
    ap.add_argument("--parts", action="store_true")
    ap.add_argument("--tasks", action="store_true",
                    help="--parts times the default chunks as tasks (run_tasks)")
    ap.add_argument("--vs-tasks", action="store_true",
                    help="also time the default chunks as tasks and gather (the way before "
                         "run_direct), interleaved with the other two")
    args = ap.parse_args()
    reuse = not args.no_reuse

    study = pneuma.Study.from_toml(args.study)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, \
            Client(cluster) as client:
        client.run(lambda: __import__("pneuma") and None)  # warm imports
        pneuma.distributed.sweep(study, client, args.chunk_size, threads_per_task=1, reuse=reuse)
        local_t, dask_t, tasks_t = [], [], []
        for _ in range(args.repeats):
            t, local = timed(lambda: pneuma.sweep(study, threads=2, reuse=reuse))
            local_t.append(t)
            t, dist = timed(lambda: pneuma.distributed.sweep(
                study, client, args.chunk_size, threads_per_task=1, reuse=reuse))
            dask_t.append(t)
            if args.vs_tasks:
                t, tasked = timed(lambda: tasks_sweep(study, client, reuse))
                tasks_t.append(t)
        a, b = local.to_pandas(), dist.to_pandas()
        same = a.equals(b) and local.rows == dist.rows
        if args.vs_tasks:
            same = same and a.equals(tasked.to_pandas()) and local.rows == tasked.rows
        if args.parts:
            parts(study, client, args, reuse)
    lm, dm = statistics.median(local_t), statistics.median(dask_t)
    paired = statistics.median(d / l for d, l in zip(dask_t, local_t))
    load = os.getloadavg()[0]
    chunk = args.chunk_size or "default"
    print(f"study {os.path.relpath(args.study, ROOT)}, {len(a)} runs, chunk size {chunk}, "
          f"reuse {'on' if reuse else 'off'}, {args.repeats} repeats, "
          f"load average {load:.2f}")
    print(f"local 2 threads: median {lm:.3f} s (min {min(local_t):.3f}, max {max(local_t):.3f})")
    print(f"dask 2 workers:  median {dm:.3f} s (min {min(dask_t):.3f}, max {max(dask_t):.3f})")
    print(f"dask / local = {dm / lm:.3f} (median of paired ratios {paired:.3f}); "
          f"identical runs tables: {same}")
    if tasks_t:
        tm = statistics.median(tasks_t)
        tp = statistics.median(t / l for t, l in zip(tasks_t, local_t))
        print(f"dask as tasks:   median {tm:.3f} s (min {min(tasks_t):.3f}, max {max(tasks_t):.3f}); "
              f"tasks / local = {tm / lm:.3f} (median of paired ratios {tp:.3f})")
    if not same:
        raise SystemExit("the dask sweep's runs differ from the local sweep's")


if __name__ == "__main__":
    main()
