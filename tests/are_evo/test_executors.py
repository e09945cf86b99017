"""Executors: serial and process pools; a dead worker costs only its evaluation."""

import os
import signal
import sys
import time
from functools import partial
from pathlib import Path

import pytest

from are_evo.evolution import RunConfig, RunDatabase, episode_seed, evaluate
from are_evo.evolution._run import drive
from are_evo.executors import (
    EXECUTOR_TEXTS,
    EXECUTORS,
    ProcessExecutor,
    SerialExecutor,
    WorkerLost,
    make_executor,
    signals_as_interrupts,
)


def square(x):
    return x * x


def fail(message):
    raise RuntimeError(message)


def die():
    os.kill(os.getpid(), signal.SIGKILL)


def pid_after(seconds):
    time.sleep(seconds)
    return os.getpid()


def test_serial_runs_at_submission():
    executor = SerialExecutor()
    future = executor.submit(square, 7)
    assert future.done() and executor.result(future) == 49
    failing = executor.submit(fail, "boom")
    with pytest.raises(RuntimeError, match="boom"):
        executor.result(failing)


def test_process_pool_runs_in_parallel_workers():
    with ProcessExecutor(2) as executor:
        futures = [executor.submit(pid_after, 0.5) for _ in range(2)]
        pids = {executor.result(f) for f in futures}
        assert len(pids) == 2 and os.getpid() not in pids
        assert set(executor.pids()) == pids
        futures = [executor.submit(square, k) for k in range(6)]
        done = executor.wait_first(futures)
        assert done and all(f.done() for f in done)
        assert [executor.result(f) for f in futures] == [k * k for k in range(6)]


def test_a_dead_worker_is_lost_and_the_pool_replaced():
    with ProcessExecutor(2) as executor:
        dying, other = executor.submit(die), executor.submit(pid_after, 2.0)
        with pytest.raises(WorkerLost):
            executor.result(dying)
        try:  # the broken pool loses the other call too, unless it answered first
            executor.result(other)
        except WorkerLost:
            pass
        assert executor.result(executor.submit(square, 3)) == 9  # a fresh pool


def test_make_executor():
    assert isinstance(make_executor("serial"), SerialExecutor)
    assert make_executor("process", 3).workers == 3
    assert make_executor("process").workers == (os.cpu_count() or 1)
    with pytest.raises(ValueError, match="unknown executor"):
        make_executor("cluster")
    with pytest.raises(ValueError, match="at least 1"):
        make_executor("process", 0)


# -- the driver on a process pool with dying workers ------------------------------------


def evaluate_dying_once(genome_json, *, marker, **options):
    """Evaluate, but the first call (no marker yet) kills its own worker process."""
    if not Path(marker).exists():
        Path(marker).touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return evaluate(genome_json, **options)


def evaluate_slowly(genome_json, **options):
    time.sleep(0.3)
    return evaluate(genome_json, **options)


def evaluate_raising(genome_json, **options):
    raise RuntimeError("the evaluator broke")


def _run(tmp_path, executor, evaluator, budget=8, on_record=None):
    config = RunConfig(budget=budget, population=4, duration=2.0, seed=5)
    ame = config.new_loop()
    with RunDatabase.create(tmp_path / "run.db", config.to_dict(), ame.state(),
                            executor="process", workers=executor.workers) as database:
        with executor:
            drive(ame, executor, database, config, evaluator=evaluator,
                  on_record=on_record)
        rows = database.query("SELECT id, status, counted, error FROM evaluation")
    assert ame.counted == budget == sum(r["counted"] for r in rows)
    assert len({r["id"] for r in rows}) == len(rows) == ame.told
    return rows


def test_run_completes_when_a_worker_dies_mid_evaluation(tmp_path):
    marker = tmp_path / "died"
    rows = _run(tmp_path, ProcessExecutor(2), partial(evaluate_dying_once, marker=marker))
    assert marker.exists()
    assert all(r["status"] != "failed" for r in rows)  # the lost ones ran again


def test_run_completes_when_a_pool_process_is_killed(tmp_path):
    executor = ProcessExecutor(2)
    killed = []

    def kill_a_worker(candidate, result, counted):
        if not killed:
            killed.append(executor.pids()[0])
            os.kill(killed[0], signal.SIGKILL)

    rows = _run(tmp_path, executor, evaluate_slowly, on_record=kill_a_worker)
    assert killed and all(r["status"] != "failed" for r in rows)


def evaluate_dying_for(genome_json, *, victim_seed, **options):
    """Evaluate, but kill the worker whenever the episode seed is ``victim_seed``."""
    if options["seed"] == victim_seed:
        os.kill(os.getpid(), signal.SIGKILL)
    return evaluate(genome_json, **options)


def test_a_candidate_whose_worker_always_dies_is_recorded_failed(tmp_path):
    victim = episode_seed(5, 0)  # candidate 0 of the run of _run
    rows = _run(tmp_path, ProcessExecutor(1), partial(evaluate_dying_for, victim_seed=victim))
    failed = [r for r in rows if r["status"] == "failed"]
    assert [r["id"] for r in failed] == [0] and "worker died 3 times" in failed[0]["error"]


def test_an_evaluator_that_raises_is_recorded_failed(tmp_path):
    rows = _run(tmp_path, SerialExecutor(), evaluate_raising, budget=4)
    assert all(r["status"] == "failed" and "the evaluator broke" in r["error"]
               for r in rows)


@pytest.mark.slow
def test_ray_executor_on_a_local_ray(tmp_path):
    ray = pytest.importorskip("ray")
    from are_evo.executors import RayExecutor

    # Ray's workers cannot import this test module: ship its functions by value
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    executor = RayExecutor(2)  # starts a local Ray, shut down when the run closes it
    assert executor.workers == 2
    assert executor.result(executor.submit(square, 5)) == 25
    with pytest.raises(RuntimeError, match="boom"):
        executor.result(executor.submit(fail, "boom"))
    with pytest.raises(WorkerLost):
        executor.result(executor.submit(die))
    marker = tmp_path / "died"
    rows = _run(tmp_path, executor, partial(evaluate_dying_once, marker=marker))
    assert marker.exists() and all(r["status"] != "failed" for r in rows)


class Flaky(SerialExecutor):
    """A serial executor whose calls named in ``lose`` lose their worker that many times."""

    def __init__(self, lose):
        super().__init__()
        self.lose = dict(lose)

    def result(self, future):
        value = future.result()
        if self.lose.get(value, 0) > 0:
            self.lose[value] -= 1
            raise WorkerLost(f"lost {value}")
        return value


def test_dispatcher_retries_lost_workers_and_records_failures():
    from are_evo.executors import Dispatcher

    dispatcher = Dispatcher(Flaky({4: 1}), lambda error: f"failed: {error}", max_attempts=3)
    for key in (3, 1, 2, 4):
        dispatcher.submit(key, lambda k: k * k if k != 4 else (_ for _ in ()).throw(
            ValueError("no")), key)
    assert dispatcher.idle == 0 and len(dispatcher) == 4
    done = dispatcher.finished()  # key 2 lost its worker: submitted again, not given
    assert done == [(1, 1), (3, 9), (4, "failed: ValueError: no")]  # in key order
    assert len(dispatcher) == 1 and dispatcher.finished() == [(2, 4)]
    assert len(dispatcher) == 0
    with pytest.raises(RuntimeError, match="no call in flight"):
        dispatcher.finished()


def test_dispatcher_gives_up_after_max_attempts():
    from are_evo.executors import Dispatcher

    dispatcher = Dispatcher(Flaky({9: 5}), lambda error: f"failed: {error}", max_attempts=3)
    dispatcher.submit("a", square, 3)
    assert dispatcher.finished() == [("a", "failed: its worker died 3 times (lost 9)")]
    with pytest.raises(ValueError, match="max_attempts"):
        Dispatcher(SerialExecutor(), str, max_attempts=0)


def test_many_workers_per_core_are_warned_about(caplog):
    cores = os.cpu_count() or 1
    with caplog.at_level("WARNING", logger="are_evo.executors"):
        assert make_executor("process", 4 * cores).workers == 4 * cores  # nothing started
        assert not caplog.records
        make_executor("process", 4 * cores + 1)
    assert f"{4 * cores + 1} worker processes on {cores} cores" in caplog.text


def test_signals_as_interrupts_raise_keyboard_interrupt_then_restore_the_handlers():
    before = signal.getsignal(signal.SIGTERM)
    received: list[int] = []
    with pytest.raises(KeyboardInterrupt), signals_as_interrupts(received):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises as soon as the signal arrives
    assert received == [signal.SIGTERM] and signal.getsignal(signal.SIGTERM) is before


def test_every_executor_has_its_text():
    assert set(EXECUTOR_TEXTS) == set(EXECUTORS) and next(iter(EXECUTOR_TEXTS)) == "process"
