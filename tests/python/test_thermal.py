"""Radiative heat exchange (`radiosity.thermal`): a ball in a room against the two-surface
enclosure, the energy balance, script-F, and bad thermal models."""

import numpy as np
import pytest

import radiosity

SIGMA = 5.670374419e-8


def room(ball_boundary=None, **room_boundary):
    """A box room (ε 0.5, 300 K unless given) around an icosphere ball (ε 0.8, 600 K unless given)."""
    s = radiosity.Scene()
    s.set_camera(eye=[0, 0, 0.9], look_at=[0, 0, 0], fov=60, resolution=[8, 8])
    s.add_material("wall", reflectance=0.5, emissivity=0.5)
    s.add_material("hot", reflectance=0.2, emissivity=0.8)
    s.add_box(min=[-1, -1, -1], max=[1, 1, 1], material="wall", inward=True, name="room",
              **(room_boundary or {"temperature": 300.0}))
    s.add_object("sphere", "hot", name="ball", radius=0.3, icosphere=True, segments=1,
                 **(ball_boundary or {"temperature_c": 326.85}))
    return s


def test_a_ball_in_a_room_matches_the_two_surface_enclosure():
    r = radiosity.thermal(room(), script_f=True)
    assert r["names"] == ["room", "ball"]
    for key in ["area", "emissivity", "temperature", "heat_flux", "heat", "radiosity", "irradiation"]:
        assert isinstance(r[key], np.ndarray) and r[key].dtype == np.float64 and r[key].shape == (2,)
    np.testing.assert_allclose(r["temperature"], [300.0, 600.0])
    np.testing.assert_array_equal(r["emissivity"], [0.5, 0.8])
    a_room, a_ball = r["area"]
    expected = SIGMA * (600.0**4 - 300.0**4) / (1 / 0.8 + a_ball / a_room * (1 / 0.5 - 1))
    assert r["heat_flux"][1] == pytest.approx(expected, rel=5e-3)
    assert r["heat"].sum() == pytest.approx(0, abs=1e-9 * abs(r["heat"][1]))
    assert r["balance"] < 1e-9 and r["ambient_heat"] == 0
    # script-F: reciprocal, rows sum to ε in a closed room
    F = r["script_f"]
    A = r["area"][:, None] * F
    np.testing.assert_allclose(A, A.T, rtol=1e-9)
    np.testing.assert_allclose(F.sum(axis=1), [0.5, 0.8], rtol=1e-9)


def test_an_adiabatic_ball_passes_on_what_it_gets():
    s = room(ball_boundary={"adiabatic": True})
    s.set_thermal(ambient_temperature_c=0.0)
    r = radiosity.thermal(s, facets=True)
    assert len(r["names"]) == 6 + 80
    ball = np.array([n.startswith("ball/") for n in r["names"]])
    np.testing.assert_allclose(r["heat_flux"][ball], 0, atol=1e-9)
    # a closed room: the ambient is seen through the factors' error only; the ball takes the room's temperature
    np.testing.assert_allclose(r["temperature"][ball], 300.0, rtol=1e-3)


def test_band_emissivities_reach_the_solve_and_a_grey_list_is_the_grey_exchange():
    # one value in each of two bands is the grey exchange
    grey = radiosity.thermal(room())
    s = room()
    s.set_thermal(bands=[4.0])
    s.add_material("wall", reflectance=0.5, emissivity=[0.5, 0.5])
    banded = radiosity.thermal(s)
    np.testing.assert_allclose(banded["heat_flux"], grey["heat_flux"], rtol=1e-9)
    # a wall black in the long-wave band and nearly white below 4 µm: the two-surface
    # enclosure summed over the bands, each band's share of σT⁴ from Planck's law
    s.add_material("wall", reflectance=0.5, emissivity=[0.05, 1.0])
    r = radiosity.thermal(s)
    from scipy.integrate import quad

    def below(lt):  # the black body's fraction below λT (µm K)
        z = 14387.768775039337 / lt
        return 15 / np.pi**4 * quad(lambda x: x**3 * np.exp(-x) / -np.expm1(-x), z, np.inf)[0]

    a_room, a_ball = r["area"]
    expected = 0.0
    for eps_wall, lo, hi in [(0.05, 0.0, 4.0), (1.0, 4.0, np.inf)]:
        def share(t):
            return (below(hi * t) if np.isfinite(hi) else 1.0) - (below(lo * t) if lo > 0 else 0.0)
        e_ball, e_room = share(600.0) * SIGMA * 600.0**4, share(300.0) * SIGMA * 300.0**4
        expected += (e_ball - e_room) / (1 / 0.8 + a_ball / a_room * (1 / eps_wall - 1))
    assert r["heat_flux"][1] == pytest.approx(expected, rel=5e-3)
    assert r["heat"].sum() == pytest.approx(0, abs=1e-9 * abs(r["heat"][1]))
    # the room's total emissivity at its 300 K: 99.8% of its emission is beyond 4 µm
    assert r["emissivity"][0] == pytest.approx(0.05 * below(1200.0) + 1.0 * (1 - below(1200.0)), rel=1e-9)
    # script-F is for grey surfaces
    with pytest.raises(radiosity.InvalidArgument, match="script-F"):
        radiosity.thermal(s, script_f=True)


def test_bad_thermal_models_name_the_place():
    with pytest.raises(radiosity.SceneError, match="emissivity 1.5 of material `hot` is outside"):
        s = room()
        s.add_material("hot", reflectance=0.2, emissivity=1.5)
    with pytest.raises(radiosity.SceneError, match="gives two boundary conditions"):
        room(ball_boundary={"temperature": 300.0, "heat_flux": 5.0})
    with pytest.raises(radiosity.SceneError, match="below absolute zero"):
        room(ball_boundary={"temperature": -1.0})
    with pytest.raises(radiosity.RadiosityError, match="no object has a fixed temperature"):
        radiosity.thermal(room(ball_boundary={"heat_flux": 10.0}, adiabatic=True))
    with pytest.raises(radiosity.RadiosityError, match="takes a Scene"):
        radiosity.thermal([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
