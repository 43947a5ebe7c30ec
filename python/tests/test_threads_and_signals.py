"""The GIL is released during a build, progress is reported, Ctrl-C interrupts."""

import os
import signal
import threading

import pytest

import confmap
from conftest import ROOT

SCENE_2 = ROOT / "meshes/double_turret/scene.toml"  # 42 M configurations


def test_a_python_thread_runs_during_a_build():
    """A pure-Python job that needs the GIL for about a tenth of the build's time finishes
    while the build is still running; were the GIL held, it could not start before the end."""
    started, state = threading.Event(), {"building": False, "finished_while_building": None}

    def job():
        started.wait()
        n = 0
        while n < 1_000_000:
            n += 1
        state["finished_while_building"] = state["building"]

    t = threading.Thread(target=job)
    t.start()
    calls = []
    state["building"] = True
    started.set()
    cs = confmap.build(SCENE_2, backend="cpu", progress=lambda d, n: calls.append((d, n)))
    state["building"] = False
    t.join()
    assert cs.colliding > 0
    assert state["finished_while_building"] is True
    assert calls, "no progress reported"
    done = [d for d, _ in calls]
    assert done == sorted(done)
    assert calls[-1][0] == calls[-1][1] > 0
    assert all(0 <= d <= n for d, n in calls)


def test_progress_true_and_bad_progress():
    cs = confmap.build(ROOT / "meshes/dual_arm_scara/scene.toml", backend="cpu", progress=True)
    assert len(cs) == 22 * 26 * 22 * 26
    with pytest.raises(TypeError):
        confmap.build(ROOT / "meshes/dual_arm_scara/scene.toml", progress=42)


def test_an_exception_in_the_progress_callback_stops_the_build():
    def boom(done, total):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        confmap.build(SCENE_2, backend="cpu", progress=boom)


def test_ctrl_c_raises_keyboard_interrupt(tmp_path):
    def interrupt(done, total):
        os.kill(os.getpid(), signal.SIGINT)

    # Python's own Ctrl-C handler, whatever this process inherited: started in the background
    # by a non-interactive shell (`bash .ci/run &`), SIGINT is ignored and Python installs none.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            confmap.build(SCENE_2, backend="cpu", progress=interrupt)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert list(tmp_path.iterdir()) == []
    # The interpreter and the module go on working.
    assert len(confmap.build(ROOT / "meshes/dual_arm_scara/scene.toml", backend="cpu")) > 0
