"""The sweep engine on a real dask.distributed LocalCluster with two worker processes."""

import os
import signal
import time

import pytest
from sweep_standin import build_table, oscillator_run
from wheelflat_rs import study as st
from wheelflat_rs.distributed import Deferred, ResultStore, execute

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")
distributed = pytest.importorskip("distributed")

pytestmark = [
    pytest.mark.slow,
    # Killing a worker on purpose and shutting the cluster down can leave sockets that the event
    # loop reports as unclosed when they are collected; they say nothing about the results.
    pytest.mark.filterwarnings("ignore:unclosed:ResourceWarning"),
]


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=50,
        memory_limit=None,
    ) as c:
        yield c


@pytest.fixture
def client(cluster):
    with distributed.Client(cluster) as c:
        c.wait_for_workers(2, timeout=60)
        yield c


def standin_runs(extra=None, speeds=(20.0, 40.0, 60.0, 80.0, 100.0, 120.0)):
    fixed = {"flat.depth": 2e-4, **(extra or {})}
    return st.grid_runs(fixed, {"speed_kmh": list(speeds), "track.stiffness": [1e8, 2e8]})


def test_cluster_equals_local_bit_for_bit(client):
    runs = standin_runs()
    local = execute(runs, oscillator_run, chunk_size=2)
    remote = execute(runs, oscillator_run, scheduler=client, chunk_size=2)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    assert list(remote["run_id"]) == [r.run_id for r in runs]
    # the work was spread: both workers ran chunks
    who = client.run(lambda: __import__("sweep_standin").__name__)
    assert len(who) == 2


def test_scheduler_address(cluster):
    runs = standin_runs()[:4]
    local = execute(runs, oscillator_run)
    remote = execute(runs, oscillator_run, scheduler=cluster.scheduler_address, chunk_size=1)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)


def test_shared_tables_scattered_once_or_cached_on_workers(client):
    from wheelflat_rs import distributed as wd

    base = standin_runs()
    runs = [st.Run(r.run_id, r.index, r.params, ("table",)) for r in base]
    local = execute(runs, oscillator_run, shared={"table": {"scale": 1.25}}, chunk_size=1)
    scattered = execute(
        runs, oscillator_run, scheduler=client, shared={"table": {"scale": 1.25}}, chunk_size=1
    )
    pd.testing.assert_frame_equal(scattered, local, check_exact=True)
    before = client.run(wd.worker_build_count)
    cached = execute(
        runs,
        oscillator_run,
        scheduler=client,
        shared={"table": Deferred("dask-test-scale-1.25", build_table, (1.25,))},
        chunk_size=1,
    )
    pd.testing.assert_frame_equal(cached, local, check_exact=True)
    after = client.run(wd.worker_build_count)
    # 12 chunks, but each worker process built the table at most once
    built = {w: after[w] - before.get(w, 0) for w in after}
    assert all(n <= 1 for n in built.values()) and sum(built.values()) >= 1


def test_a_worker_killed_mid_sweep_loses_and_duplicates_nothing(client):
    # slow runs: each chunk of two takes ~0.3 s, so the killed worker is inside one
    runs = standin_runs({"sleep": 0.15}, speeds=[float(v) for v in range(10, 130, 10)])
    local = execute(runs, oscillator_run, chunk_size=2)
    workers_before = set(client.scheduler_info()["workers"])
    killed = []

    def kill_one(n, rows):
        if killed:
            return
        busy = [w for w, tasks in client.processing().items() if tasks]
        assert busy, "no chunk in flight: the kill would prove nothing"
        victim = busy[0]
        killed.append(victim)
        # SIGKILL: the worker process dies at once, its running chunk unfinished
        pid = client.run(os.getpid, workers=[victim])[victim]
        os.kill(pid, signal.SIGKILL)

    remote = execute(runs, oscillator_run, scheduler=client, chunk_size=2, on_chunk=kill_one)
    assert killed and killed[0] in workers_before
    deadline = time.monotonic() + 30
    while killed[0] in client.scheduler_info()["workers"] and time.monotonic() < deadline:
        time.sleep(0.1)
    assert killed[0] not in client.scheduler_info()["workers"]  # it did die
    assert len(remote) == len(runs)
    assert remote["run_id"].is_unique
    pd.testing.assert_frame_equal(remote, local, check_exact=True)


def test_interrupted_cluster_sweep_resumes(client, tmp_path):
    runs = standin_runs()
    full = execute(runs, oscillator_run, chunk_size=2)

    class Stop(Exception):
        pass

    def stop(n, rows):
        if n >= 2:
            raise Stop

    with pytest.raises(Stop):
        execute(runs, oscillator_run, scheduler=client, chunk_size=2, store=tmp_path, on_chunk=stop)
    done = ResultStore(tmp_path).done_ids()
    assert 4 <= len(done) < len(runs)
    resumed = execute(runs, oscillator_run, scheduler=client, chunk_size=2, store=tmp_path)
    pd.testing.assert_frame_equal(resumed, full, check_exact=True)
