import os
import pathlib

import pytest

import radiosity

ROOT = pathlib.Path(__file__).resolve().parents[2]

# RADIOSITY_NO_SKIPS=1 (scripts/test.sh, so CI): a skipped test fails the run. The optional
# dependencies (scipy, tqdm, mypy, dask) are skipped over only where they are not installed.
_SKIPPED = []


def pytest_runtest_logreport(report):
    if report.skipped and not hasattr(report, "wasxfail"):
        _SKIPPED.append(f"{report.nodeid}: {report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr}")


def pytest_sessionfinish(session, exitstatus):
    if os.environ.get("RADIOSITY_NO_SKIPS") and _SKIPPED and exitstatus == 0:
        session.exitstatus = 1


def pytest_terminal_summary(terminalreporter):
    if os.environ.get("RADIOSITY_NO_SKIPS") and _SKIPPED:
        terminalreporter.write_line(
            f"RADIOSITY_NO_SKIPS: {len(_SKIPPED)} test(s) skipped, which fails the run "
            "(install what they need, as scripts/test.sh does):",
            red=True,
        )
        for line in _SKIPPED:
            terminalreporter.write_line(f"  {line}")


@pytest.fixture
def root():
    return ROOT


def closed_room(reflectance=0.5, emission=1.0, element_size=0.5):
    """A closed room (inward box) with one material everywhere: B = E / (1 − ρ) exactly."""
    s = radiosity.Scene()
    s.set_camera(eye=[1, 1, 1.9], look_at=[1, 1, 0], fov=60, resolution=[16, 12])
    s.add_material("glow", reflectance=reflectance, emission=emission)
    s.add_box(min=[0, 0, 0], max=[2, 2, 2], material="glow", inward=True, name="room")
    s.set_meshing(element_size=element_size)
    return s


@pytest.fixture
def room():
    return closed_room()


@pytest.fixture(scope="session")
def cornell_solution():
    return radiosity.Scene.cornell_box().solve(element_size=100)
