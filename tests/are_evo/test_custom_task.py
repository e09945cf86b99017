"""Evolution for your own task, named ``package.module:factory``."""

import sqlite3
import textwrap

import pytest

from are_evo.cli import main
from are_evo.evolution import RunConfig
from are_sim import get_task

FACTORY = textwrap.dedent('''
    from are_sim.arenas import ExplorationArena
    from are_sim.tasks import Progress, Task

    def far_away(*, duration=60.0):
        """Go as far from the start as you can in a small arena."""
        return Task(name="far_away", arena=ExplorationArena(), start=(0.0, 0.0), yaw=0.0,
                    duration=duration, scorer=Progress(distance=1.0))

    def not_a_task(*, duration=60.0):
        return 42

    def raises(*, duration=60.0):
        raise RuntimeError("no arena\\nhere")
''')


@pytest.fixture
def task_module(tmp_path, monkeypatch):
    (tmp_path / "my_tasks.py").write_text(FACTORY)
    (tmp_path / "broken_tasks.py").write_text("1 / 0\n")  # importing it raises
    monkeypatch.syspath_prepend(str(tmp_path))
    return "my_tasks"


def test_get_task_imports_a_factory(task_module):
    task = get_task(f"{task_module}:far_away", duration=5.0)
    assert task.name == "far_away" and task.duration == 5.0


@pytest.mark.parametrize("name, message", [
    ("swim", "unknown task 'swim'"),
    ("no_such_module:f", "cannot import it"),
    ("my_tasks:missing", "cannot import it"),
    ("my_tasks:not_a_task", "returned int, not an are_sim.Task"),
    ("my_tasks:raises", r"its factory raised RuntimeError: no arena\\nhere$"),
    ("broken_tasks:f", r"cannot import it \(ZeroDivisionError: division by zero\)"),
])
def test_bad_task_names_are_refused(task_module, name, message):
    with pytest.raises(ValueError, match=message):
        RunConfig(task=name, budget=4, population=2)


def test_a_run_evolves_for_the_custom_task(task_module, tmp_path, capsys):
    run_dir = tmp_path / "run"
    assert main(["evolve", str(run_dir), "--task", f"{task_module}:far_away", "--budget", "4",
                 "--population", "2", "--duration", "2", "--executor", "serial"]) == 0
    with sqlite3.connect(run_dir / "run.db") as db:
        rows = db.execute("SELECT fitness, summary FROM evaluation WHERE status = 'ok'"
                          ).fetchall()
    assert rows and all(0.0 <= fitness <= 1.0 for fitness, _ in rows)
    assert all("distance_m" in summary for _, summary in rows)  # the Progress scorer's
    capsys.readouterr()
    assert main(["evolve", str(run_dir), "--resume", "--task", "explore"]) == 2
    assert "--task explore: the run was started with my_tasks:far_away" in \
        capsys.readouterr().err


def test_a_stored_configuration_is_read_without_importing_its_task(task_module):
    import sys

    doc = RunConfig(task=f"{task_module}:far_away", budget=4, population=2).to_dict()
    sys.modules.pop(task_module)
    read = RunConfig.from_dict(doc, import_task=False)
    assert read.task == f"{task_module}:far_away" and not read.task_built
    assert task_module not in sys.modules
    missing = RunConfig.from_dict({**doc, "task": "no_such_module:f"}, import_task=False)
    assert not missing.task_built  # not imported, so not known to be missing
    assert RunConfig.from_dict(doc).task_built and task_module in sys.modules
    shipped = RunConfig.from_dict({**doc, "task": "hill"}, import_task=False)
    assert shipped.task_built  # a shipped task is built: it is no one's code
    for bad in ("swim", "a b:c", "mod:", ":f", "mod:f\nx", "mod:f:g"):
        with pytest.raises(ValueError, match="unknown task"):
            RunConfig.from_dict({**doc, "task": bad}, import_task=False)
    with pytest.raises(ValueError, match="task must be a task name"):
        RunConfig.from_dict({**doc, "task": 5}, import_task=False)


def test_a_factory_that_raises_is_one_line_and_no_run(task_module, tmp_path, capsys):
    run_dir = tmp_path / "run"
    assert main(["evolve", str(run_dir), "--task", f"{task_module}:raises", "--budget", "4",
                 "--population", "2", "--executor", "serial"]) == 2
    err = capsys.readouterr().err
    assert err == "are: evolve: task 'my_tasks:raises': its factory raised RuntimeError: " \
                  "no arena\\nhere\n"
    assert not run_dir.exists()
