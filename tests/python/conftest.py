import pathlib

import pytest

import radiosity

ROOT = pathlib.Path(__file__).resolve().parents[2]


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
