"""Long calls: progress callbacks, exceptions from them, Ctrl-C, and the GIL released."""

import _thread
import io
import signal
import threading
import time

import pytest

import radiosity
from conftest import closed_room


def test_callback_sees_every_stage():
    calls = []
    radiosity.Scene.cornell_box().solve(element_size=100, progress=lambda *a: calls.append(a))
    stages = list(dict.fromkeys(c[0] for c in calls))
    assert stages[0] == "burial test" and "form factors" in stages and stages[-1].startswith("solve")
    for stage in stages:
        seen = [(d, t) for s, d, t in calls if s == stage]
        done = [d for d, _ in seen]
        assert done[0] == 0 and done[-1] == seen[-1][1], stage  # starts at 0, ends at total
        assert done == sorted(done), stage


def test_callback_exception_stops_the_work():
    class Stop(Exception):
        pass

    def progress(stage, done, total):
        if stage == "form factors" and done > 0:
            raise Stop(stage)

    scene = radiosity.Scene.cornell_box()
    t = time.perf_counter()
    with pytest.raises(Stop):
        scene.solve(element_size=12, progress=progress)
    assert time.perf_counter() - t < 10


def test_keyboard_interrupt_cancels_the_core():
    # about 7,000 elements: the form factors take seconds. The Ctrl-C comes while they run,
    # sent from the first progress report of the form factors that shows work done, and the
    # core must stop within a few seconds of it.
    # A process started in the background by a shell without job control inherits SIGINT as
    # ignored, and then interrupt_main does nothing: the test installs Python's own handler.
    scene = radiosity.Scene.cornell_box()
    sent = []

    def progress(stage, done, total):
        if stage == "form factors" and 0 < done < total and not sent:
            sent.append(time.perf_counter())
            _thread.interrupt_main()

    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            scene.solve(element_size=12, progress=progress)
    finally:
        signal.signal(signal.SIGINT, before)
    assert sent, "the form factors never reported progress"
    elapsed = time.perf_counter() - sent[0]
    assert elapsed < 5, elapsed


def test_gil_is_released_during_a_solve():
    scene = closed_room(element_size=0.1)  # 2,400 elements
    ticks = 0
    result = {}

    def work():
        result["solution"] = scene.solve()

    th = threading.Thread(target=work)
    th.start()
    while th.is_alive():
        ticks += 1
        time.sleep(0.001)
    th.join()
    assert result["solution"].n_elements == 2400
    assert ticks > 20  # the main thread kept running while the core worked


def test_tqdm_adapter():
    pytest.importorskip("tqdm")
    from radiosity.progress import TqdmProgress

    out = io.StringIO()
    with TqdmProgress(file=out, mininterval=0) as bar:
        closed_room().solve(progress=bar)
    text = out.getvalue()
    assert "form factors" in text and "100%" in text


def test_not_callable():
    with pytest.raises(TypeError, match="progress must be a callable"):
        closed_room().solve(progress=3)


def test_the_scene_can_change_during_a_solve():
    # the scene is copied when solve starts: changing it from the callback (the calling thread)
    # or from another thread raises nothing, and the running solve keeps the scene it started with
    scene = closed_room(element_size=0.5)
    changed = []

    def progress(stage, done, total):
        if not changed:
            scene.set_meshing(element_size=0.25)
            worker = threading.Thread(target=lambda: scene.add_material("late", reflectance=0.1))
            worker.start()
            worker.join()
            changed.append(stage)

    solution = scene.solve(progress=progress)
    assert changed
    assert "late" in scene.to_toml()
    assert solution.n_elements == closed_room(element_size=0.5).solve().n_elements
    assert scene.solve().n_elements > solution.n_elements
