"""The engine on a real 2-process LocalCluster: the same bytes as one worker in this
process, a killed worker's task run again, an interrupted run resumed to the same bytes."""

from __future__ import annotations

import os
import sys

import cloudpickle
import pytest

from traversa import engine
from traversa.cli import main
from traversa.experiments.episodes import generate
from traversa.storage import dataset

from .conftest import TINY_PARAMS

FILES = ("features.npz", "episodes.parquet", "outcomes.parquet", "meta.json")

# The workers are other processes: they get this module's functions by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module")
def cluster():
    with engine.connect(2) as client:
        yield client


def same_files(a, b) -> None:
    for name in FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def _worker_settings() -> tuple:
    import dask

    return (
        os.environ.get("MALLOC_TRIM_THRESHOLD_"),
        os.environ.get("OPENBLAS_NUM_THREADS"),
        dask.config.get("distributed.worker.profile.enabled"),
    )


def test_local_workers_keep_glibcs_dynamic_mmap_threshold(cluster):
    """dask's default MALLOC_TRIM_THRESHOLD_ made every episode 40% slower: the local
    workers start without it (BLAS still on one thread, no statistical profiler)."""
    settings = cluster.run(_worker_settings)
    assert len(settings) == 2
    assert all(s == (None, "1", False) for s in settings.values()), settings
    assert "MALLOC_TRIM_THRESHOLD_" not in os.environ


def test_a_cluster_makes_the_bytes_of_one_worker(tiny_params, tmp_path, cluster):
    generate(tiny_params, out_dir=tmp_path / "one", workers=1, progress=False)
    generate(tiny_params, out_dir=tmp_path / "two", progress=False, client=cluster)
    same_files(tmp_path / "one", tmp_path / "two")


def _setup(marker: str) -> str:
    return marker


def _die_once(marker: str, x: int) -> int:
    """Kills its own worker process the first time any task runs, then squares."""
    if x == 1 and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return x * x


def test_a_killed_workers_task_runs_again(tmp_path, cluster):
    marker = str(tmp_path / "died")
    results = list(
        engine.run(_setup, (marker,), _die_once, range(6), progress=False, client=cluster)
    )
    assert os.path.exists(marker)  # the worker did die
    assert results == [x * x for x in range(6)]  # in task order, none lost


def test_an_interrupted_run_resumes_to_the_same_bytes(tiny_params, tmp_path, cluster, monkeypatch):
    generate(tiny_params, out_dir=tmp_path / "whole", progress=False, client=cluster)

    real_save = dataset.save_chunk
    saved = []

    def save_then_interrupt(path, arrays):
        if len(saved) == 2:
            raise KeyboardInterrupt  # Ctrl-C after two chunks were written
        saved.append(path.name)
        real_save(path, arrays)

    out = tmp_path / "interrupted"
    monkeypatch.setattr(dataset, "save_chunk", save_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        generate(tiny_params, out_dir=out, progress=False, client=cluster)
    assert sorted(p.name for p in (out / "partial").glob("chunk_*.npz")) == saved
    assert saved == ["chunk_00000.npz", "chunk_00001.npz"]  # written in task order

    saved.clear()
    monkeypatch.setattr(dataset, "save_chunk", lambda p, a: saved.append(p.name) or real_save(p, a))
    generate(tiny_params, out_dir=out, progress=False, client=cluster)
    assert saved == ["chunk_00002.npz"]  # only the unfinished chunk ran again
    same_files(tmp_path / "whole", out)


@pytest.mark.parametrize("address", ["localhost:8786", "tcp://", "tcp://host:99999", "http://h:1"])
def test_a_malformed_scheduler_address_is_one_line(address):
    with pytest.raises(engine.EngineError, match="expected tcp://HOST:PORT"):
        engine.check_address(address)


def test_an_unreachable_scheduler_is_one_line(monkeypatch):
    monkeypatch.setattr(engine, "CONNECT_TIMEOUT_S", 1)
    with pytest.raises(engine.EngineError, match="tcp://127.0.0.1:9: cannot connect"):
        with engine.connect(1, "tcp://127.0.0.1:9"):
            pass


def test_the_command_line_refuses_a_bad_scheduler(capsys):
    assert main(["generate", "--params", str(TINY_PARAMS), "--scheduler", "nowhere"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "traversa: error: --scheduler 'nowhere': expected tcp://HOST:PORT"


def test_params_name_a_bad_scheduler():
    from traversa.config import ConfigError, load_params

    from .conftest import PARAMS_YAML

    with pytest.raises(ConfigError, match=r"engine\.scheduler: expected tcp://HOST:PORT"):
        load_params(PARAMS_YAML, overlay={"engine": {"scheduler": "my-host:8786"}})
