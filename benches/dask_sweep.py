#!/usr/bin/env python3
"""A study swept on a dask LocalCluster against the same study swept locally.

Both sides run in this one script, interleaved, on warm processes (the
cluster is started and every worker has imported pneuma before anything is
timed):

* local: ``pneuma.sweep(study, threads=2)`` (rayon, 2 threads);
* dask: ``pneuma.distributed.sweep(study, client, chunk_size)`` on a
  ``LocalCluster(n_workers=2, threads_per_worker=1, processes=True)``,
  each task on one rayon thread (``threads_per_task=1``); the chunks are
  the default (``pneuma.distributed.default_chunks``: two per worker
  thread, the runs that share axis runs together) unless a chunk size
  (consecutive runs) is given.

``--no-reuse`` turns the sharing of identical axis runs off on both sides.

It checks that both give the same runs table, bit for bit, and prints the
median wall times and their ratio.

    python benches/dask_sweep.py [studies/grid-6561.toml] [--repeats 5] [--chunk-size N] [--no-reuse]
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study", nargs="?", default=os.path.join(ROOT, "studies", "grid-6561.toml"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--chunk-size", type=int, default=None)
    ap.add_argument("--no-reuse", action="store_true")
    args = ap.parse_args()
    reuse = not args.no_reuse

    study = pneuma.Study.from_toml(args.study)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: __import__("pneuma") and None)  # warm imports
        pneuma.distributed.sweep(study, client, args.chunk_size, threads_per_task=1, reuse=reuse)
        local_t, dask_t = [], []
        for _ in range(args.repeats):
            t, local = timed(lambda: pneuma.sweep(study, threads=2, reuse=reuse))
            local_t.append(t)
            t, dist = timed(lambda: pneuma.distributed.sweep(
                study, client, args.chunk_size, threads_per_task=1, reuse=reuse))
            dask_t.append(t)
        a, b = local.to_pandas(), dist.to_pandas()
        same = a.equals(b) and local.rows == dist.rows
    lm, dm = statistics.median(local_t), statistics.median(dask_t)
    load = os.getloadavg()[0]
    chunk = args.chunk_size or "default"
    print(f"study {os.path.relpath(args.study, ROOT)}, {len(a)} runs, chunk size {chunk}, "
          f"reuse {'on' if reuse else 'off'}, {args.repeats} repeats, load average {load:.2f}")
    print(f"local 2 threads: median {lm:.3f} s (min {min(local_t):.3f}, max {max(local_t):.3f})")
    print(f"dask 2 workers:  median {dm:.3f} s (min {min(dask_t):.3f}, max {max(dask_t):.3f})")
    print(f"dask / local = {dm / lm:.3f}; identical runs tables: {same}")
    if not same:
        raise SystemExit("the dask sweep's runs differ from the local sweep's")


if __name__ == "__main__":
    main()
