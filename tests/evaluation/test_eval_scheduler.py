"""`drilldiag evaluate --scheduler`: the runner's runs on a Dask cluster through the fleet executor, their
results written by the client, and finished runs reused as with the process pool."""

import io
import sys

import cloudpickle
import pytest
from dask.distributed import LocalCluster

from drilldiag.cli import main
from drilldiag.evaluation import runner
from drilldiag.fleet.executor import ClusterChoice, FleetExecutor

# The workers cannot import this test module: send its functions by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])


def square(run: dict) -> dict:
    return {"value": run["x"] ** 2}


RUNS = [{"x": x} for x in range(5)]


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_runs_on_a_scheduler_equal_the_in_process_runs_and_are_reused(cluster, tmp_path):
    local = runner.run_all(RUNS, tmp_path / "local", square, workers=1, progress=None)
    with FleetExecutor(ClusterChoice(scheduler=cluster.scheduler_address)) as executor:
        remote = runner.run_all(RUNS, tmp_path / "remote", square, progress=None, mapper=executor.map)
        line = io.StringIO()
        again = runner.run_all(RUNS, tmp_path / "remote", square, progress=line, mapper=executor.map)
    expected = [{"value": x * x} for x in range(5)]
    assert [p["result"] for p in remote] == [p["result"] for p in local] == expected
    assert [p["key"] for p in remote] == [p["key"] for p in local]
    assert again == remote and "5 reused" in line.getvalue()


def test_evaluate_names_an_unreachable_scheduler(tmp_path, capsys):
    nowhere = ["--scheduler", "tcp://127.0.0.1:9"]
    code = main(["evaluate", "small", "--results", str(tmp_path), *nowhere, "--quiet"])
    assert code == 2
    assert "cannot reach the Dask scheduler tcp://127.0.0.1:9" in capsys.readouterr().err
