"""pneuma.optimize: typed evaluations, the optimum as a dict, identical to
the CLI's files, bad input as ConfigError naming the key."""

import csv
import json
import subprocess

import numpy as np
import pytest

import pneuma

SEARCH = {
    "search": {
        "name": "py-search",
        "profile": "paper",
        "t_end": 3.0,
        "samples": 32,
        "max_evaluations": 150,
        "seed": 3,
        "starts": 2,
    },
    "base": {"cylinder_a": {"supply_pressure": 701325.0}},
    "factor": [
        {"name": "P2", "parameters": "cylinder_a.stroke", "min": 0.1, "max": 0.3},
        {"name": "ML", "parameters": "load_mass", "values": [1.5, 3.0, 4.5]},
    ],
    "objective": [{"metric": "settling_time", "goal": "minimize"}],
    "constraint": [{"metric": "steady_state_error", "abs": True, "max": 0.02}],
}


@pytest.fixture(scope="module")
def result():
    return pneuma.optimize(SEARCH, threads=2)


def test_columns_are_typed_and_the_optimum_is_the_best_feasible(result):
    ev = result.evaluations
    assert ev["eval"].dtype == np.int64 and list(ev["eval"][:3]) == [1, 2, 3]
    assert ev["ML"].dtype == np.int64 and set(ev["ML"]) <= {1, 2, 3}
    assert ev["feasible"].dtype == np.bool_
    assert ev["settling_time"].dtype == np.float64
    assert isinstance(ev["stage"], list) and ev["stage"][0] == "global"
    assert len(ev["eval"]) <= 150
    t = np.where(ev["feasible"], ev["settling_time"], np.inf)
    best = int(np.argmin(t))
    assert result.optimum["evaluation"] == best + 1
    assert result.optimum["metrics"]["settling_time"] == t[best]
    assert result.optimum["reproduced"] is True
    assert abs(result.optimum["metrics"]["steady_state_error"]) <= 0.02
    assert "## Answer" in result.report


def test_to_pandas_keeps_the_types(result):
    pd = pytest.importorskip("pandas")
    df = result.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df["eval"].dtype == np.int64 and df["feasible"].dtype == bool
    assert list(df.columns) == result.columns


SEARCH_TOML = """
[search]
name = "py-file"
profile = "paper"
t_end = 3.0
samples = 32
max_evaluations = 120
seed = 5
starts = 2

[[factor]]
name = "P1"
parameters = ["cylinder_a.area_cap", "cylinder_a.area_rod"]
min = [25e-5, 18e-5]
max = [64e-5, 45e-5]

[[factor]]
name = "ML"
parameters = "load_mass"
values = [1.5, 3.0, 4.5]

[[objective]]
metric = "settling_time"
goal = "minimize"

[[objective]]
metric = ["air_kg_a", "air_kg_b"]
goal = "minimize"
"""


def test_files_equal_the_cli_and_the_in_memory_result(tmp_path, pneuma_bin):
    if pneuma_bin is None:
        pytest.skip("no pneuma binary (set PNEUMA_BIN)")
    path = tmp_path / "search.toml"
    path.write_text(SEARCH_TOML)
    py = pneuma.optimize(str(path), threads=1, out=tmp_path / "py")
    subprocess.run(
        [pneuma_bin, "optimize", str(path), "--out", str(tmp_path / "cli"), "-q", "--threads", "2"],
        check=True, capture_output=True,
    )
    for name in ["evaluations.csv", "optimum.json", "pareto.csv", "report.md"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert py.optimum == json.loads((tmp_path / "cli" / "optimum.json").read_text())
    mem = pneuma.optimize(str(path))
    assert mem.optimum == py.optimum and mem.report == py.report
    with open(tmp_path / "cli" / "evaluations.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(py.evaluations["eval"])
    assert [float(r["settling_time"] or "nan") for r in rows] == pytest.approx(
        list(py.evaluations["settling_time"]), nan_ok=True, rel=0, abs=0)
    assert len(py.optimum["pareto"]) >= 2 and py.optimum["compromise"] in py.optimum["pareto"]


def test_bad_input_names_the_key():
    bad = json.loads(json.dumps(SEARCH))
    bad["objective"][0]["metric"] = "settling_tme"
    with pytest.raises(pneuma.ConfigError) as e:
        pneuma.optimize(bad)
    assert "settling_tme" in str(e.value) and "settling_time" in str(e.value)
    bad = json.loads(json.dumps(SEARCH))
    bad["factor"][0]["min"] = 0.5
    with pytest.raises(pneuma.ConfigError) as e:
        pneuma.optimize(bad)
    assert e.value.key == "factor[0].max"


def test_the_dask_path_writes_the_files_of_a_local_search(tmp_path, dask_client):
    """The global stage on a 2-worker LocalCluster, the local stage as a
    resume of its rows: every file equals a local search's, byte for byte."""
    import pneuma.distributed as pdist

    local_dir, dask_dir = tmp_path / "local", tmp_path / "dask"
    local = pneuma.optimize(SEARCH, threads=2, out=str(local_dir))
    res = pdist.optimize(SEARCH, dask_client, str(dask_dir), chunk_size=8, threads_per_task=1)
    assert res.optimum == local.optimum
    names = ["evaluations.csv", "search.toml", "optimum.json", "report.md"]
    for name in names:
        assert (dask_dir / name).read_bytes() == (local_dir / name).read_bytes(), name
    # Every global-stage row came from the workers.
    stages = res.evaluations["stage"]
    n_global = pneuma._pneuma.optimize_global_size(pneuma._pneuma.optimize_text(SEARCH))
    assert stages[:n_global] == ["global"] * n_global
