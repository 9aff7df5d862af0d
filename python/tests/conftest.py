"""Shared fixtures: the repository root, the release CLI binary and a
two-worker dask LocalCluster client."""

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def cli_binary():
    env = os.environ.get("PNEUMA_BIN")
    if env:
        # A wrong setting is a broken test set-up, not a reason to skip the
        # comparisons with the CLI.
        if not (Path(env).exists() or shutil.which(env)):
            raise RuntimeError(f"PNEUMA_BIN={env!r} names no executable")
        return env
    for name in ("pneuma", "pneuma.exe"):
        for target in (os.environ.get("CARGO_TARGET_DIR"), ROOT / "target"):
            if target:
                p = Path(target) / "release" / name
                if p.exists():
                    return str(p)
    return None


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def pneuma_bin():
    b = cli_binary()
    if b is None:
        pytest.skip(
            "no pneuma CLI binary: build it with `cargo build --release -p pneuma-cli` "
            "or set PNEUMA_BIN (scripts/test-python does this)"
        )
    return b


@pytest.fixture(scope="session")
def dask_client():
    """A ``dask.distributed`` client of a LocalCluster of two worker
    processes with one thread each (skipped without dask)."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=None,
        host="127.0.0.1",
        worker_dashboard_address=None,
    ) as cluster, distributed.Client(cluster) as client:
        yield client
