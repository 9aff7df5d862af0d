"""The engine runs with the GIL released: two Python threads sweeping at
once take clearly less wall time than the same two sweeps one after the
other.

Timing test (the only one): each sweep uses a one-thread rayon pool, so on
the 2-core machine the concurrent pair should take about half the time of
the sequential pair (ratio ~0.5-0.6); the bound 0.8 leaves a generous
margin for a loaded machine, and the measurement is tried up to four
times (a machine shared with compilers can starve one thread for a while).
Around each try a sweep in a 2-thread rayon pool is timed against one in a
1-thread pool (no Python threads, so no GIL): if the machine never gave a
second core, the test skips instead of failing (see the test's comment);
the load-independent test below still checks the GIL release.
The study is the 81-run full factorial of studies/full-factorial.toml with
its full-grid check off and an outer array of 3 x 3 supply pressures
(729 simulations, about a second per sweep on one core).
"""

import threading
import time

import pytest

import pneuma


def study(root):
    tomllib = pytest.importorskip("tomllib")
    path = root / "studies" / "full-factorial.toml"
    if path.exists():
        with open(path, "rb") as f:
            spec = tomllib.load(f)
    else:
        with open(root / "studies" / "l9.toml", "rb") as f:
            spec = tomllib.load(f)
        spec["study"]["design"] = "full-factorial"
        spec.pop("reference", None)
        for fac in spec["factor"]:
            fac.pop("column", None)
    spec["study"]["check_full"] = False
    spec["noise"] = [
        {"name": "supply_a", "parameters": "cylinder_a.supply_pressure",
         "levels": [651325.0, 701325.0, 751325.0]},
        {"name": "supply_b", "parameters": "cylinder_b.supply_pressure",
         "levels": [181325.0, 201325.0, 221325.0]},
    ]
    spec["study"]["name"] = "gil"
    return pneuma.Study(spec)


def measure(s):
    t0 = time.perf_counter()
    a = pneuma.sweep(s, threads=1)
    b = pneuma.sweep(s, threads=1)
    sequential = time.perf_counter() - t0

    results = [None, None]

    def work(i):
        results[i] = pneuma.sweep(s, threads=1)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    t0 = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    concurrent = time.perf_counter() - t0
    assert results[0].rows == a.rows == b.rows == results[1].rows
    return sequential, concurrent


def rust_two_thread_ratio(s):
    """Wall time of one sweep in a 2-thread pool over one in a 1-thread pool:
    how much of a second core the machine gives us right now (no Python
    threads involved, so the GIL plays no part)."""
    t0 = time.perf_counter()
    pneuma.sweep(s, threads=1)
    one = time.perf_counter() - t0
    t0 = time.perf_counter()
    pneuma.sweep(s, threads=2)
    return (time.perf_counter() - t0) / one


def test_two_threads_run_concurrently(root):
    s = study(root)
    assert s.n_runs == 81 and s.noise_conditions == 9
    pneuma.sweep(s, threads=1)  # warm up
    tries = []
    for _ in range(4):
        before = rust_two_thread_ratio(s)
        sequential, concurrent = measure(s)
        after = rust_two_thread_ratio(s)
        ratio = concurrent / sequential
        tries.append(
            (round(sequential, 2), round(concurrent, 2), round(ratio, 2), round(before, 2), round(after, 2))
        )
        print(
            f"GIL: sequential {sequential:.2f} s, concurrent {concurrent:.2f} s, ratio {ratio:.2f} "
            f"(2-thread rayon pool vs 1, before/after: {before:.2f}/{after:.2f})"
        )
        if ratio < 0.8:
            return
    # With the GIL held the Python threads would run one after the other
    # while a 2-thread rayon pool still ran about twice as fast: a try on a
    # quiet machine (the pool fast both before and after) that shows no
    # speed-up is a failure. When no try found the machine quiet (other
    # processes had the second core), the measurement says nothing.
    quiet = [t for t in tries if max(t[3], t[4]) < 0.75]
    if not quiet:
        pytest.skip(
            "machine too busy to measure: a 2-thread rayon pool was not clearly faster "
            f"than 1 around any try (sequential, concurrent, ratio, pool before, after): {tries}"
        )
    assert min(t[2] for t in quiet) < 0.8, tries


def test_python_keeps_running_during_a_sweep(root):
    """Load-independent check: while one thread sweeps, the main thread's
    Python loop keeps running (with the GIL held for the sweep, its longest
    pause would be the whole sweep)."""
    s = study(root)
    done = []
    th = threading.Thread(target=lambda: done.append(pneuma.sweep(s, threads=1)))
    stamps = [time.perf_counter()]
    th.start()
    while th.is_alive():
        stamps.append(time.perf_counter())
    th.join()
    total = stamps[-1] - stamps[0]
    longest = max(b - a for a, b in zip(stamps, stamps[1:]))
    print(f"GIL: sweep {total:.2f} s, longest pause of the Python loop {longest * 1e3:.1f} ms")
    assert done and len(done[0].rows) == 729
    assert longest < 0.3 * total, (longest, total)
