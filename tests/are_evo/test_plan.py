"""Planning a training before any work (are_evo.downstream.plan_training) and the check
that a continued run, training or campaign keeps its configuration
(are_evo.evolution.check_kept): the refusals name the arguments."""

from types import SimpleNamespace

import pytest

from are_evo.downstream import (
    DOWNSTREAM_TASKS,
    TrainConfig,
    TrainDatabase,
    TrainJob,
    parse_tasks,
    plan_training,
)
from are_evo.evolution import KeptConfigError, changed_field, check_kept


def test_parse_tasks():
    assert parse_tasks("all") == DOWNSTREAM_TASKS
    assert parse_tasks(" hill, push,hill ,") == ("hill", "push")
    for text in ("", ",", "hill,fly"):
        with pytest.raises(ValueError, match=rf"^argument tasks={text}: expected "):
            parse_tasks(text)


def test_changed_field_and_check_kept():
    stored = SimpleNamespace(budget=10, seed=0)
    assert changed_field({"seed": 0, "budget": 10}, stored) is None
    assert changed_field({"seed": 0, "budget": 7}, stored) == "budget"
    check_kept({"seed": 0}, stored, "run")
    with pytest.raises(KeptConfigError) as refused:
        check_kept({"seed": 0, "budget": 7}, stored, "campaign", continued="continued")
    error = refused.value
    assert (error.field, error.value, error.stored) == ("budget", 7, 10)
    assert str(error) == ("budget=7: the campaign was started with 10, and a continued "
                          "campaign keeps its configuration")


@pytest.fixture
def robot(tmp_path, design_json):
    path = tmp_path / "roller.json"
    path.write_text(design_json)
    return path


def test_a_robot_file_plans_its_jobs_in_its_directory(tmp_path, robot):
    plan = plan_training(robot, tmp_path / "out", tasks="hill,push", config={"budget": 5})
    assert plan.directory == tmp_path / "out" and not plan.resume
    assert plan.config == TrainConfig(budget=5) and plan.job_count == 2
    assert [(j.robot, j.task) for j in plan.jobs] == [("roller", "hill"), ("roller", "push")]
    assert plan_training(robot, tmp_path / "out", tasks=["hill"]).job_count == 1


def test_refusals_name_the_arguments(tmp_path, robot, bare_design_json):
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    cases = [
        ((tmp_path / "nothing",), {}, "no such file or directory"),
        ((run_dir,), {"tasks": "hill"}, r"not a run directory \(no run.db\)"),
        ((run_dir, "x"), {}, r"^argument out=x: a run directory trains in place \(.*\); "
                             "pass out=None$"),
        ((robot,), {"tasks": "hill"}, "needs out=DIR"),
        ((robot, robot), {"tasks": "hill"}, "^argument out: .*is a file"),
        ((robot, tmp_path / "o"), {}, "^argument tasks: say which tasks"),
        ((robot, tmp_path / "o"), {"tasks": "hill", "config": {"population": 1}},
         "^argument config: population must be"),
    ]
    for args, kwargs, match in cases:
        with pytest.raises(ValueError, match=match):
            plan_training(*args, **kwargs)
    bare = tmp_path / "bare.json"
    bare.write_text(bare_design_json)
    with pytest.raises(ValueError, match="is not viable"):
        plan_training(bare, tmp_path / "o", tasks="hill")


def test_a_resumed_training_keeps_its_configuration_and_tasks(tmp_path, robot, design_json):
    out = tmp_path / "out"
    out.mkdir()
    TrainDatabase.create(out / "train.db", TrainConfig(budget=9).to_dict(),
                         [TrainJob("roller", "hill", design_json)], [None], ["x"],
                         executor="serial", workers=1).close()
    with pytest.raises(ValueError, match="a training is there; pass resume=True"):
        plan_training(robot, out, tasks="hill")
    plan = plan_training(robot, out, config={"budget": 9}, resume=True)
    assert plan.resume and plan.config.budget == 9 and plan.job_count == 1
    assert [(j.robot, j.task) for j in plan.jobs] == [("roller", "hill")]
    with pytest.raises(KeptConfigError, match=r"^budget=5: the training was started with 9"):
        plan_training(robot, out, config={"budget": 5}, resume=True)
    with pytest.raises(ValueError, match=r"^argument tasks=push: the training was started "
                                         r"for hill$"):
        plan_training(robot, out, tasks="push", resume=True)


def test_stop_rules_read_the_texts_of_the_command_line():
    from are_evo.downstream import StopRules

    assert StopRules.parse_texts({"target": "off", "collapse_std": 0.1, "ipop": "on",
                                  "budget": 4}) == {
        "target": None, "collapse_std": 0.1, "ipop": True, "budget": 4}
    assert StopRules.parse_texts({"ipop": "off", "methods": "off"}) == {
        "ipop": False, "methods": "off"}


def test_plan_run_makes_a_new_configuration_or_checks_the_stored_one(tmp_path):
    from are_evo.evolution import RunConfig, evolve, plan_run

    run_dir = tmp_path / "run"
    assert plan_run(run_dir, {"budget": 2, "population": 2, "duration": 1.0},
                    resume=False) == RunConfig(budget=2, population=2, duration=1.0)
    with pytest.raises(ValueError, match=r"^argument config: "):
        plan_run(run_dir, {"budget": 0}, resume=False)
    evolve(run_dir, RunConfig(budget=2, population=2, duration=1.0), executor="serial")
    with pytest.raises(ValueError, match="pass resume=True"):
        plan_run(run_dir, {}, resume=False)
    assert plan_run(run_dir, {"budget": 2}, resume=True) is None
    assert plan_run(run_dir, {"budget": 3}, resume=True) is None  # extends it (evolve)
    with pytest.raises(KeptConfigError, match=r"^duration=2.0: the run was started with 1"):
        plan_run(run_dir, {"budget": 3, "duration": 2.0}, resume=True)
