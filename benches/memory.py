"""Peak memory and wall time of whole sweeps: the 729-run and 6,561-run grids.

Runs `pneuma sweep` on studies/grid-729.toml and studies/grid-6561.toml,
alternating, `--repeat` times each, and prints the median peak RSS (the
kernel's ru_maxrss of the child), the median wall time and the ratio of the
two grids' peaks (the target: the 6,561-run grid within 15 % of the 729-run
one), with the sharing of identical axis runs on (the default) and, with
`--no-reuse`, off. Build the CLI first: `cargo build --release -p pneuma-cli`.

The peak is measured by GNU time (`/usr/bin/time`, Debian package `time`):
a child forked from Python inherits Python's own high-water mark in its
ru_maxrss, which would hide the sweep's.

    python benches/memory.py [--bin target/release/pneuma] [--vs /tmp/pneuma-main0]
                             [--threads 2] [--repeat 5] [--no-reuse]
"""

import argparse
import os
import statistics
import subprocess
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GRIDS = ["grid-729", "grid-6561"]


GNU_TIME = "/usr/bin/time"


def run_once(binary: str, study: str, threads: int, out: str, reuse: bool) -> tuple[float, float]:
    """(peak RSS in MB, wall seconds) of one sweep."""
    report = out + ".time"
    cmd = [GNU_TIME, "-f", "%M %e", "-o", report, binary, "sweep",
           str(ROOT / "studies" / f"{study}.toml"), "--no-plots", "-q",
           "--threads", str(threads), "--out", out] + ([] if reuse else ["--no-reuse"])
    done = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed")
    kb, wall = Path(report).read_text().split()[-2:]
    return float(kb) / 1024.0, float(wall)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "pneuma"))
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-reuse", action="store_true")
    ap.add_argument("--vs", help="a second binary, run alternately with --bin")
    args = ap.parse_args()
    if not os.access(GNU_TIME, os.X_OK):
        raise SystemExit(f"{GNU_TIME} not found: install GNU time (apt install time)")
    bins = [args.bin] + ([args.vs] if args.vs else [])
    rss = {(b, g): [] for b in bins for g in GRIDS}
    wall = {(b, g): [] for b in bins for g in GRIDS}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            for i, b in enumerate(bins):
                for g in GRIDS:
                    out = os.path.join(tmp, f"{i}-{g}")
                    m, s = run_once(b, g, args.threads, out, not args.no_reuse)
                    rss[(b, g)].append(m)
                    wall[(b, g)].append(s)
    reuse = "off" if args.no_reuse else "on"
    for b in bins:
        print(f"{b}: threads {args.threads}, reuse {reuse}, {args.repeat} runs each, medians")
        print("| grid | peak RSS (MB) | wall (s) |\n|---|---|---|")
        for g in GRIDS:
            print(f"| {g} | {statistics.median(rss[(b, g)]):.2f} "
                  f"| {statistics.median(wall[(b, g)]):.2f} |")
        ratios = [y / x for x, y in zip(rss[(b, GRIDS[0])], rss[(b, GRIDS[1])])]
        print(f"peak RSS ratio 6561/729: median {statistics.median(ratios):.3f} "
              f"(range {min(ratios):.3f}-{max(ratios):.3f})")


if __name__ == "__main__":
    main()
