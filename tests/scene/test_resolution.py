"""`--resolution f`: heavier particles, fewer flames, the same sound speed, viscosity and
conduction."""

import json

import numpy as np
import pytest

from kazakami.cli import main
from kazakami.lattice import lattice_for
from kazakami.scene import SceneError, load_scene
from kazakami.settle import open_faces, pair_pass_accelerations


@pytest.mark.parametrize("f", [0.5, 0.25])
def test_scaling_of_mass_radius_counts_and_constants(f):
    full, coarse = load_scene("fig9a-inflow"), load_scene("fig9a-inflow", resolution=f)
    assert coarse.air.mass == pytest.approx(full.air.mass / f**3)
    assert coarse.model.c_int == pytest.approx(full.model.c_int / f**2)
    assert coarse.model.c_vis == pytest.approx(full.model.c_vis / f)
    assert coarse.model.c_con == pytest.approx(full.model.c_con * f**2)
    keep = ("c_buo", "c_rad", "gravity", "k", "weight")
    assert [getattr(coarse.model, k) for k in keep] == [getattr(full.model, k) for k in keep]
    assert coarse.time == full.time and coarse.boundary == full.boundary  # speeds, v_min, ...
    (e0,), (e1,) = full.explosion, coarse.explosion
    assert e1.count == round(e0.count * f**3) and e1.mass == pytest.approx(e0.mass / f**3)
    assert (e1.position, e1.radius, e1.velocity, e1.temperature, e1.ignition_time) == (
        e0.position, e0.radius, e0.velocity, e0.temperature, e0.ignition_time)
    lf, lc = lattice_for(full), lattice_for(coarse)
    assert lc.r_air == pytest.approx(lf.r_air / f) and lc.spacing == pytest.approx(lf.spacing / f)
    # lattice cells per axis f times as many (each length holds whole spacings)
    assert np.all(np.abs(np.array(lc.cells) - f * np.array(lf.cells)) <= 1)
    assert f"resolution {f:g}" in coarse.scene.description


def test_resolution_one_is_the_scene_itself_and_bad_factors_are_refused():
    assert load_scene("demo", resolution=1.0) == load_scene("demo")
    for bad in (0.0, -0.5, 1.5):
        with pytest.raises(SceneError, match=r"--resolution: expected a number in \(0, 1\]"):
            load_scene("demo", resolution=bad)


@pytest.mark.parametrize("f", [0.5, 0.3])
def test_sound_speed_viscosity_and_conduction_are_kept(f):
    """The dimensionless numbers of the flow: the lattice sound speed `s sqrt(c_int / (2 r m))`
    (Mach numbers of the unscaled speeds), the kinematic viscosity `(c_vis / m) s^2` (Reynolds
    number), the heat diffusivity `c_con s^2`, and a flame's overlap energy against its kinetic
    energy at the source's speed, `c_int R (1 - d/R)^2 / 2` over `m v^2 / 2`."""
    def numbers(scene):
        lat, m, e = lattice_for(scene), scene.model, scene.explosion[0]
        s, r, mass = lat.spacing, lat.r_air, scene.air.mass
        r_flame = r * (e.temperature / scene.air.temperature) ** (1 / 3)
        R = r + r_flame
        overlap = m.c_int * R * (1 - s / R) ** 2 / 2
        return np.array([s * np.sqrt(m.c_int / (2 * r * mass)), m.c_vis / mass * s**2,
                         m.c_con * s**2, overlap / (0.5 * e.mass * np.sum(np.square(e.velocity)))])

    full, coarse = load_scene("fig9a-inflow"), load_scene("fig9a-inflow", resolution=f)
    np.testing.assert_allclose(numbers(coarse), numbers(full), rtol=1e-9)
    # ... while the old scaling (c_int, c_vis times f^-3, c_con kept) changed all of them
    old = coarse.model_copy(update={"model": coarse.model.model_copy(update={
        "c_int": full.model.c_int / f**3, "c_vis": full.model.c_vis / f**3,
        "c_con": full.model.c_con})})
    assert np.all(np.abs(numbers(old) / numbers(full) - 1) > 0.1)


def test_accelerations_scale_with_f_at_the_same_configuration():
    """The same disordered packing, measured in spacings, in a box 1/f times larger, through the
    pair pass (repulsion and open-face support) at f = 1 and f = 0.5: accelerations `c_int w / m`
    times `f` (lengths 1/f longer, times 1/f longer: the same flow in the sound's units)."""
    shape = None
    acc = {}
    for f in (1.0, 0.5):
        side = 3.0 / f
        s = load_scene("demo", overrides=[f"domain.size=[{side},{side},{side}]",
                                          "explosion=[]"], resolution=f)
        lat = lattice_for(s)
        air, walls = lat.positions()
        if shape is None:
            shape = np.random.default_rng(3).uniform(-0.15, 0.15, air.shape)
        acc[f] = pair_pass_accelerations(
            air + shape * lat.spacing, walls, r=lat.r_air, mass=s.air.mass,
            temperature=s.air.temperature, box=np.array(lat.size), open_face=open_faces(lat),
            c_dis=s.air.spacing_factor, c_int=s.model.c_int, weight=s.model.weight)
    assert np.abs(acc[1.0]).max() > 1.0  # the packing is not at rest: the check has teeth
    np.testing.assert_allclose(acc[0.5], 0.5 * acc[1.0], rtol=1e-9, atol=1e-9)


def test_info_reports_the_coarse_lattice(capsys):
    assert main(["info", "fig9a-inflow", "--json"]) == 0
    full = json.loads(capsys.readouterr().out)
    assert main(["info", "fig9a-inflow", "--resolution", "0.5", "--json"]) == 0
    coarse = json.loads(capsys.readouterr().out)
    assert coarse["r_air"] == pytest.approx(2 * full["r_air"])
    assert coarse["flame"] == full["flame"] // 8
    assert main(["info", "fig9a-inflow", "--resolution", "2"]) == 2
