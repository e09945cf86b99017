"""are_evo.tracking: TensorBoard and MLflow loggers through on_record, offline (event files,
a local store), for runs and trainings; and the recipe of docs/guide/runs.md, run as written.

Skipped where the ``[tracking]`` extra is not installed (CI installs it with ``[test]``)."""

import re
import struct
import sys
from pathlib import Path

import pytest

from are_evo.downstream import StopRules, TrainConfig, TrainJob, train
from are_evo.evolution import RunConfig, RunDatabase, evolve
from are_evo.executors import SerialExecutor

ROOT = Path(__file__).resolve().parents[2]
CONFIG = RunConfig(budget=4, population=2, duration=1.0, seed=3)


@pytest.fixture(scope="module")
def run_records(tmp_path_factory):
    """The records of a tiny run, as evolve gave them, and its run directory."""
    records = []
    run_dir = tmp_path_factory.mktemp("tracked") / "run"
    evolve(run_dir, CONFIG, executor=SerialExecutor(), on_record=records.append)
    return records, run_dir


@pytest.fixture(scope="module")
def train_records(tmp_path_factory, design_json):
    """The records of a tiny training of two jobs, and its jobs as recorded."""
    records = []
    config = TrainConfig(budget=8, population=4, duration=1.0, seed=5,
                         **StopRules.off().stop_rules())
    jobs = [TrainJob("roller", task, design_json) for task in ("locomotion", "hill")]
    results = train(tmp_path_factory.mktemp("trained"), jobs, config, executor="serial",
                    on_record=records.append)
    return records, results


def event_scalars(log_dir):
    """tag -> [(step, value)] and the texts and hparams' names of a folder's TensorBoard
    event files, read from the TFRecord framing with tensorboardX's protobuf classes."""
    from tensorboardX.proto import event_pb2

    scalars, texts, plugins = {}, {}, set()
    for path in sorted(Path(log_dir).glob("events.out.tfevents.*")):
        data = path.read_bytes()
        at = 0
        while at < len(data):
            (length,) = struct.unpack("<Q", data[at:at + 8])
            event = event_pb2.Event.FromString(data[at + 12:at + 12 + length])
            at += 12 + length + 4
            for value in event.summary.value:
                plugin = value.metadata.plugin_data.plugin_name
                plugins.add(plugin)
                if value.HasField("simple_value"):
                    scalars.setdefault(value.tag, []).append((event.step, value.simple_value))
                elif plugin == "text":
                    texts[value.tag.removesuffix("/text_summary")] = b"".join(
                        value.tensor.string_val).decode("utf-8")
    return scalars, texts, plugins


def counted_fitness(run_dir):
    with RunDatabase.open(Path(run_dir) / "run.db", readonly=True) as database:
        return {r.id: r.fitness for r in database.best(100, ok_only=False)}


def test_tensorboard_logs_a_run(tmp_path, run_records):
    pytest.importorskip("tensorboardX")
    from are_evo.tracking import TensorBoardLogger

    records, run_dir = run_records
    with TensorBoardLogger(tmp_path / "tb") as logger:
        for record in records:
            logger(record)
    scalars, texts, plugins = event_scalars(tmp_path / "tb")
    steps = [r.evaluated for r in records[1:]]
    assert [s for s, _ in scalars["evolution/best"]] == steps == [1, 2, 3, 4]
    assert [v for _, v in scalars["evolution/counted"]] == [1, 2, 3, 4]
    assert [v for _, v in scalars["evolution/best"]] == pytest.approx(
        [r.best for r in records[1:]])
    fitness = counted_fitness(run_dir)
    assert [v for _, v in scalars["evolution/fitness"]] == pytest.approx(
        [fitness[r.last[0].id] for r in records[1:]])
    assert "evolution/median" in scalars and "evolution/evaluations_per_min" in scalars
    assert "hparams" in plugins
    assert "budget: 4" in texts["evolution/config"] and "task: explore" in texts[
        "evolution/config"]


def test_tensorboard_logs_a_training(tmp_path, train_records):
    pytest.importorskip("tensorboardX")
    from are_evo.tracking import TensorBoardLogger

    records, results = train_records
    logger = TensorBoardLogger(tmp_path / "tb")
    for record in records:
        logger(record)  # the last record (every job done) ends the session
    logger.close()
    with pytest.raises(RuntimeError, match="closed"):
        logger(records[-1])
    scalars, texts, _ = event_scalars(tmp_path / "tb")
    for job in results:
        name = f"training/best/{job.job.robot}/{job.job.task}"
        assert [s for s, _ in scalars[name]] == [4, 8]
        assert scalars[name][-1][1] == pytest.approx(job.best_score)
        assert f"training/generation_mean/{job.job.robot}/{job.job.task}" in scalars
    assert [v for _, v in scalars["training/jobs_done"]][-1] == 2
    assert "population: 4" in texts["training/config"]


def _mlflow_metrics(client, run_id, key):
    return [(m.step, m.value) for m in sorted(client.get_metric_history(run_id, key),
                                              key=lambda m: m.step)]


def test_mlflow_logs_a_run_and_a_training_to_a_local_file_store(tmp_path, monkeypatch,
                                                                run_records, train_records):
    pytest.importorskip("mlflow")
    from are_evo.tracking import MLflowLogger

    monkeypatch.setenv("MLFLOW_ALLOW_FILE_STORE", "true")  # MLflow 3 asks for it
    uri = (tmp_path / "mlruns").as_uri()
    records, _ = run_records
    with MLflowLogger(uri, "are-test", run_name="tiny", tags={"who": "test"}) as run_logger:
        for record in records:
            run_logger(record)
    records_t, results = train_records
    with MLflowLogger(uri, "are-test") as train_logger:
        for record in records_t:
            train_logger(record)
    client = run_logger.client
    run = client.get_run(run_logger.run_id)
    assert run.info.status == "FINISHED" and run.info.run_name == "tiny"
    assert run.data.params["budget"] == "4" and run.data.params["resumed"] == "False"
    assert run.data.tags["are.kind"] == "evolution" and run.data.tags["who"] == "test"
    best = _mlflow_metrics(client, run.info.run_id, "evolution/best")
    assert [s for s, _ in best] == [r.evaluated for r in records[1:]]
    assert [v for _, v in best] == pytest.approx([r.best for r in records[1:]])
    trained = client.get_run(train_logger.run_id)
    assert trained.data.tags["are.kind"] == "training"
    assert trained.data.params["jobs"] == "2" and trained.data.params["population"] == "4"
    for job in results:
        history = _mlflow_metrics(client, trained.info.run_id,
                                  f"training/best/{job.job.robot}/{job.job.task}")
        assert [s for s, _ in history] == [4, 8]
        assert history[-1][1] == pytest.approx(job.best_score)
    assert run_logger.experiment_id == train_logger.experiment_id  # found, not made again


def test_one_logger_follows_the_sessions_of_a_campaign(tmp_path, monkeypatch, run_records,
                                                      train_records):
    """A run, then its training, then another run (a campaign's on_record): each session
    one MLflow run, each ended FINISHED at its end."""
    pytest.importorskip("mlflow")
    from are_evo.tracking import MLflowLogger

    monkeypatch.setenv("MLFLOW_ALLOW_FILE_STORE", "true")
    with MLflowLogger((tmp_path / "mlruns").as_uri(), "are-test") as logger:
        ids = []
        for records in (run_records[0], train_records[0], run_records[0]):
            for record in records:
                logger(record)
            ids.append(logger.run_id)
    runs = [logger.client.get_run(i) for i in ids]
    assert len(set(ids)) == 3 and {r.info.status for r in runs} == {"FINISHED"}
    assert [r.data.tags["are.kind"] for r in runs] == ["evolution", "training", "evolution"]


def test_an_interrupted_session_ends_its_mlflow_run_killed(tmp_path, monkeypatch, run_records):
    pytest.importorskip("mlflow")
    from are_evo.tracking import MLflowLogger

    monkeypatch.setenv("MLFLOW_ALLOW_FILE_STORE", "true")
    records, _ = run_records
    with pytest.raises(KeyboardInterrupt), \
            MLflowLogger((tmp_path / "mlruns").as_uri(), "are-test") as logger:
        logger(records[0])
        logger(records[1])
        raise KeyboardInterrupt
    assert logger.client.get_run(logger.run_id).info.status == "KILLED"


@pytest.mark.parametrize(("name", "module"), [("TensorBoardLogger", "tensorboardX"),
                                              ("MLflowLogger", "mlflow")])
def test_a_missing_package_is_one_line_saying_how_to_install_it(monkeypatch, name, module):
    import are_evo.tracking as tracking

    monkeypatch.setitem(sys.modules, module, None)  # import raises ImportError
    with pytest.raises(ImportError) as caught:
        getattr(tracking, name)("file:./nowhere")
    assert str(caught.value) == (f"{name} needs the package {module}: "
                                 "pip install 'are-toolkit[tracking]'")


def test_a_record_of_another_kind_is_refused(tmp_path):
    pytest.importorskip("tensorboardX")
    from are_evo.tracking import TensorBoardLogger

    with TensorBoardLogger(tmp_path / "tb") as logger, \
            pytest.raises(TypeError, match="expected a RunProgress or a TrainProgress"):
        logger({"best": 1.0})


def _section(page: str, heading: str) -> str:
    return re.split(r"^## ", page.split(f"## {heading}\n", 1)[1], maxsplit=1, flags=re.M)[0]


def test_the_guides_tracking_recipe_runs_as_written(tmp_path, monkeypatch):
    """docs/guide/runs.md's section on logs and tracking: its Python blocks, run in order
    in an empty folder, write run.log, TensorBoard event files and an MLflow database
    whose values are the run's; its shell block names those paths."""
    pytest.importorskip("tensorboardX")
    pytest.importorskip("mlflow")
    pytest.importorskip("sqlalchemy")
    page = (ROOT / "docs" / "guide" / "runs.md").read_text(encoding="utf-8")
    section = _section(page, "Logs and experiment tracking")
    blocks = re.findall(r"^```python\n(.*?)^```$", section, flags=re.M | re.S)
    assert len(blocks) == 2
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "docs/guide/runs.md", "exec"), namespace)
    assert "runs/tensorboard" in section and "sqlite:///runs/mlflow.db" in section
    log = Path("runs/demo/run.log").read_text(encoding="utf-8").splitlines()
    assert " start session=new " in log[0] and " end session=finished " in log[-1]
    fitness = counted_fitness("runs/demo")
    scalars, _, _ = event_scalars("runs/tensorboard/demo")
    assert max(v for _, v in scalars["evolution/best"]) == pytest.approx(max(
        fitness.values()))
    import mlflow

    client = mlflow.MlflowClient(tracking_uri="sqlite:///runs/mlflow.db")
    (run,) = client.search_runs([client.get_experiment_by_name("are-demo").experiment_id])
    assert run.info.status == "FINISHED"
    best = _mlflow_metrics(client, run.info.run_id, "evolution/best")
    assert best[-1][1] == pytest.approx(max(counted_fitness("runs/demo-mlflow").values()))
