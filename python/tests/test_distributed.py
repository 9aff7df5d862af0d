import pytest

import pneuma

distributed = pytest.importorskip("dask.distributed")
import pneuma.distributed as pd_  # noqa: E402


def test_chunks():
    assert pd_.chunks([1, 2, 3, 4, 5], 2) == [[1, 2], [3, 4], [5]]
    with pytest.raises(ValueError):
        pd_.chunks([1], 0)


def test_local_cluster_equals_local_sweep(root):
    study = pneuma.Study.from_toml(root / "studies" / "l9.toml")
    local = pneuma.sweep(study)
    with distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=None,
        host="127.0.0.1",
        worker_dashboard_address=None,
    ) as cluster, distributed.Client(cluster) as client:
        res = pd_.sweep(study, client, chunk_size=2, threads_per_task=1)
    assert res.rows == local.rows
    assert res.analysis == local.analysis
    assert res.columns == local.columns


def test_finish_rows_rejects_missing_runs(root):
    study = pneuma.Study.from_toml(root / "studies" / "l9.toml")
    rows = pneuma._pneuma.run_chunk(study, [1, 2])
    with pytest.raises(pneuma.ConfigError, match="missing"):
        pneuma._pneuma.finish_rows(study, rows)
