"""Whole-simulation properties: closed boxes, the lattice instability, the open-face support,
determinism, resume, and every built-in scene stepping."""

import numpy as np
import pytest

from kazakami.cli import main
from kazakami.io.frames import list_frames, read_frame
from kazakami.io.steplog import read_log
from kazakami.neighbors import bin_particles
from kazakami.particles import AIR, WALL, CapacityError, Particles
from kazakami.physics.pair_pass import pair_pass
from kazakami.runner import OutputFolderError, run
from kazakami.scene import builtin_names, load_scene, validate_scene
from kazakami.simulation import Simulation

FACES = ("x-", "x+", "y-", "y+", "z-", "z+")


def _scene(size, faces, **tables):
    return validate_scene({"domain": {"size": size}, "boundary": faces,
                           "air": {"settle": "none", "jitter": 0.0}, **tables})


def test_closed_box_keeps_every_fluid_particle_inside():
    scene = _scene([4.0, 4.0, 4.0], dict.fromkeys(FACES, "wall"),
                   explosion=[{"position": [2.0, 1.0, 2.0], "count": 200, "duration": 0.1,
                               "radius": 0.5}])
    sim = Simulation(scene)
    box = sim.box
    fluid0 = None
    while sim.time < 0.3:
        sim.step()
        p = sim.particles
        fluid = p.kind != WALL
        if sim.sources[0].emitted == 200:
            fluid0 = fluid0 or int(fluid.sum())
            assert int(fluid.sum()) == fluid0
        assert (p.position[fluid] >= 0).all() and (p.position[fluid] <= box).all()
    assert fluid0 == sim.n_air_init  # ignition turns air into flames, adds none
    assert np.linalg.norm(sim.particles.velocity, axis=1).max() > 1.0  # the explosion happened


OPEN_FLOOR_BOX = {"y-": "wall", **dict.fromkeys(["x-", "x+", "y+", "z-", "z+"], "outflow")}


def test_rest_lattice_is_an_equilibrium_that_melts():
    """SPEC §4: with settle "none" a 1e-9 perturbation of the lattice grows (the model's shear
    instability). If this fails, someone "fixed" the model."""
    sim = Simulation(_scene([3.0, 3.0, 3.0], OPEN_FLOOR_BOX))
    p = sim.particles
    rec = sim.step()
    assert rec.v_max < 1e-9  # the unperturbed lattice is at rest, open faces included
    rng = np.random.default_rng(0)
    air = p.kind == AIR
    p.position[air] += rng.normal(scale=1e-9, size=(air.sum(), 3))
    speeds = []
    while sim.time < 0.5:
        speeds.append(sim.step().v_max)
    growth = np.log(speeds[-1] / max(speeds[0], 1e-30)) / sim.time
    assert speeds[-1] > 1e3 * speeds[0]
    assert growth > 20.0  # prototype: ~53 per second


def test_without_open_face_support_the_air_drains():
    sim = Simulation(_scene([3.0, 3.0, 3.0], OPEN_FLOOR_BOX, scene={"duration": 2.0}))
    sim.open_face[:] = False  # switch the support off (test only)
    n0 = sim.n_air_init
    while sim.time < 2.0:
        sim.step()
    assert sim.counts()["n_air"] < 0.1 * n0


def _support_force(d_b, velocity=(0.0, 0.0, 0.0)):
    p = Particles()
    box = np.array([4.0, 4.0, 4.0])
    p.add([[d_b, 2.0, 2.0]], velocity=np.asarray(velocity), radius=0.172765)
    grid = bin_particles(p, box, 0.2)
    open_face = np.array([1, 0, 0, 0, 0, 0], bool)
    out = pair_pass(p, grid, box, open_face, 0.8, 15.0, 0.1, 0.5, 0)
    return out.acc[0].copy()


def test_open_face_support_is_continuous_and_positional():
    r, c_dis = 0.172765, 0.8
    xs = np.linspace(-r, 2 * r * (1 - c_dis) + 0.05, 801)
    f = np.array([_support_force(x)[0] for x in xs])
    assert f[0] == pytest.approx(15.0 * (1 - c_dis) / 0.025)  # the paper's push for d_b <= 0
    assert f[-1] == 0.0  # gone beyond 2 r (1 - c_dis)
    assert np.abs(np.diff(f)).max() < 1.5 * np.abs(f[0]) * (xs[1] - xs[0]) / (2 * r * (1 - c_dis))
    for x in (-0.1, 0.0, 0.03):
        assert np.array_equal(_support_force(x), _support_force(x, velocity=(3.0, -1.0, 2.0)))


def _run(tmp_path, name, *extra):
    out = tmp_path / name
    args = ["run", "demo", "-o", str(out), "-q", "--set", "air.settle=none", "--set",
            "domain.size=[4.0, 3.0, 4.0]", "--set", "explosion[0].position=[2.0, 1.0, 2.0]",
            "--set", "explosion[0].count=300", "--set", "output.checkpoint_every=2",
            "--duration", "0.2", *extra]
    assert main(args) == 0
    return out


def _frames(out):
    return [read_frame(f) for f in list_frames(out)]


def _same(a, b):
    return len(a) == len(b) and all(
        all(np.array_equal(x[k], y[k]) for k in x) for x, y in zip(a, b))


def test_same_seed_same_frames_other_seed_different(tmp_path):
    random = ("--set", "explosion[0].mode=insert")  # ignition draws no random numbers
    a = _frames(_run(tmp_path, "a", *random))
    b = _frames(_run(tmp_path, "b", *random))
    c = _frames(_run(tmp_path, "c", *random, "--set", "scene.seed=2"))
    assert len(a) == 7  # frame 0 and six frames at 30 fps
    assert _same(a, b)
    assert not _same(a, c)
    assert set(a[-1]) >= {"position", "velocity", "temperature", "radius", "kind", "id",
                          "pending", "time", "step"}
    assert a[-1]["position"].dtype == np.float32 and a[-1]["kind"].dtype == np.uint8
    assert a[-1]["id"].dtype == np.int64 and float(a[-1]["time"]) == pytest.approx(0.2)


def test_jitter_is_the_seed_s_only_effect_on_an_ignited_lattice(tmp_path):
    """Ignition draws no random numbers and the lattice is the same for every seed: the
    seeded `air.jitter` alone makes seeds differ, so that a noise floor can be measured."""
    a = _frames(_run(tmp_path, "a"))
    b = _frames(_run(tmp_path, "b", "--set", "scene.seed=2"))
    a0 = _frames(_run(tmp_path, "a0", "--set", "air.jitter=0"))
    b0 = _frames(_run(tmp_path, "b0", "--set", "air.jitter=0", "--set", "scene.seed=2"))
    assert _same(a0, b0)
    assert not _same(a, b)
    ia, i0 = np.argsort(a[0]["id"]), np.argsort(a0[0]["id"])
    moved = np.abs(a[0]["position"][ia] - a0[0]["position"][i0]).max()
    assert 0 < moved < 1e-5  # jitter 1e-6 spacings; a spacing is 0.28


def test_jittered_is_bounded_seeded_and_off_at_zero():
    from kazakami.simulation import jittered

    x = np.random.default_rng(0).uniform(0, 5, (1000, 3))
    j1, j1b, j2 = jittered(x, 0.01, 1), jittered(x, 0.01, 1), jittered(x, 0.01, 2)
    assert np.array_equal(j1, j1b) and not np.array_equal(j1, j2)
    assert 0.009 < np.abs(j1 - x).max() <= 0.01
    assert abs(float((j1 - x).mean())) < 1e-3  # no bias
    assert jittered(x, 0.0, 1) is x


def test_resume_gives_identical_frames(tmp_path):
    full = _frames(_run(tmp_path, "full"))
    out = _run(tmp_path, "cut")
    # simulate a kill after frame 5: drop later frames and checkpoints, as if never written
    for f in list_frames(out)[6:]:
        f.unlink()
    for c in sorted((out / "checkpoints").glob("*.npz")):
        if int(c.stem.split("_")[1]) > 4:
            c.unlink()
    assert (out / "checkpoints" / "checkpoint_000004.npz").exists()
    assert main(["run", "--resume", str(out), "-q"]) == 0
    assert _same(full, _frames(out))
    log = read_log(out / "log.csv")
    assert log["step"] == list(range(1, len(log["step"]) + 1))


def test_log_columns_and_counts(tmp_path):
    log = read_log(_run(tmp_path, "log") / "log.csv")
    for c in ["step", "time", "dt", "wall_time", "n_air", "n_flame", "n_wall", "n_pending",
              "wall_corrections", "wall_impulse_y", "v_max", "kinetic_energy"] + [
              f"{e}_{f}" for e in ("outflow", "inflow") for f in FACES]:
        assert c in log
    # flames due by the start of the last step: 300 over the demo's 1.5 s emission window
    assert log["n_flame"][-1] == int(300 * log["time"][-2] / 1.5 + 1e-9) > 0
    assert all(b > a for a, b in zip(log["time"], log["time"][1:]))


def test_output_folder_is_never_mixed(tmp_path):
    out = _run(tmp_path, "once")
    with pytest.raises(OutputFolderError, match="already holds a run"):
        run(Simulation(load_scene(out / "scene.toml")), out, progress=False)
    assert main(["run", "demo", "-o", str(out), "-q"]) == 2
    assert len(list_frames(out)) == 7  # untouched


def test_capacity_is_checked_loudly():
    p = Particles(capacity=4, max_capacity=10)
    p.add(np.zeros((8, 3)))
    with pytest.raises(CapacityError, match="limit is 10"):
        p.add(np.zeros((3, 3)))
    assert p.n == 8 and list(p.id) == list(range(8))


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_scenes_step(name):
    scene = load_scene(name)
    small = scene.domain.size[0] * scene.domain.size[1] * scene.domain.size[2] < 2000
    overrides = ['air.settle="none"']
    if not small:  # crop the paper's domains, keeping their boundary setup and explosion
        L = [min(v, 6.0) for v in scene.domain.size]
        overrides.append(f"domain.size={L}")
        for i, e in enumerate(scene.explosion):
            overrides += [
                f"explosion[{i}].position={[min(p, l / 2) for p, l in zip(e.position, L)]}",
                f"explosion[{i}].count=200", f"explosion[{i}].start=0.0",
                # Fig. 9's jet lasts 8 s in a ball of radius 3: scaled to the cropped box, so
                # that flames are due within the five steps
                f"explosion[{i}].duration={min(e.duration, 0.05)}",
                f"explosion[{i}].radius={min(e.radius, 1.0)}",
            ]
    sim = Simulation(load_scene(name, overrides=overrides))
    for _ in range(5):
        sim.step()
    assert sim.counts()["n_flame"] > 0
    assert np.isfinite(sim.particles.position).all()


QUIET_BOX = {"domain": {"size": [4.0, 3.0, 4.0]}, "boundary": OPEN_FLOOR_BOX,
             "scene": {"duration": 2.0}}


def test_settled_box_stays_quiet_and_drains_without_support():
    """SPEC §4–5: after the default settle a box with a wall floor and open faces stays quiet
    for 2 s; the same settled box without the open-face support loses most of its air."""
    quiet = Simulation(validate_scene(QUIET_BOX))
    assert quiet.settle.method == "fire" and quiet.settle.removed > 0
    n0 = quiet.n_air_init
    v_max = 0.0
    while quiet.time < 2.0:
        v_max = max(v_max, quiet.step().v_max)
    assert n0 - quiet.counts()["n_air"] < 0.01 * n0
    assert v_max < 0.1

    leaky = Simulation(validate_scene(QUIET_BOX))  # same settle, from the cache
    assert leaky.settle.cached
    leaky.open_face[:] = False  # switch the support off (test only)
    while leaky.time < 2.0:
        leaky.step()
    assert leaky.counts()["n_air"] < 0.1 * n0


def test_ctrl_c_stops_cleanly_and_resume_matches(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    args = ["-q", "--set", "air.settle=none", "--set", "domain.size=[4.0, 3.0, 4.0]",
            "--set", "explosion[0].position=[2.0, 1.0, 2.0]", "--set", "explosion[0].count=300",
            "--set", "output.checkpoint_every=3", "--duration", "1.0"]
    cmd = [sys.executable, "-m", "kazakami.cli", "run", "demo"]
    out = tmp_path / "stopped"
    proc = subprocess.Popen(cmd + ["-o", str(out)] + args, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while len(list_frames(out)) < 5 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout
    frames = list_frames(out)
    assert 5 <= len(frames) < 31
    for f in frames:  # every written frame is complete and readable
        assert read_frame(f)["position"].shape[1] == 3
    assert main(["run", "--resume", str(out), "-q"]) == 0
    reference = _frames(_run_full(tmp_path, args))
    assert _same(reference, _frames(out))


def _run_full(tmp_path, args):
    out = tmp_path / "reference"
    assert main(["run", "demo", "-o", str(out)] + args) == 0
    return out


def test_a_frame_between_steps_lies_on_each_particles_straight_path():
    """`frame_particles(t)` for `t` at the step's start gives back the positions the step
    started from (semi-implicit Euler moves `u dt` with the final `u`, the wall support
    included); at the step's end, the positions themselves."""
    scene = _scene([4.0, 3.0, 3.0], {"x-": "wall", "x+": "wall", "y-": "wall", "y+": "outflow",
                                      "z-": "periodic", "z+": "periodic"},
                   explosion=[{"position": [2.0, 1.0, 1.5], "count": 60, "duration": 0.05,
                               "radius": 0.4, "velocity": [3.0, 0.0, 4.0]}])
    sim = Simulation(scene)
    for _ in range(40):
        sim.step()
    p = sim.particles
    before = dict(zip(p.id.tolist(), p.position.copy()))
    t0 = sim.time
    sim.step()
    p = sim.particles
    at_start = sim.frame_particles(t0)
    np.testing.assert_array_equal(sim.frame_particles(sim.time).position, p.position)
    z = sim.box[2]
    moved = 0
    for i, pid in enumerate(p.id.tolist()):
        if pid not in before:
            continue
        expected, got = before[pid], at_start.position[i]
        dz = (got[2] - expected[2] + z / 2) % z - z / 2  # crossed z: re-entered at the other face
        np.testing.assert_allclose([got[0], got[1], expected[2] + dz], expected, atol=1e-9)
        moved += np.abs(p.position[i] - expected).max() > 1e-6
    assert moved > 50


def test_steps_do_not_land_on_frames_and_every_frame_is_at_its_time(tmp_path):
    """Frames fall between steps: no step is shortened for one (at 7 fps no frame time is a
    multiple of `dt_max`), and frame `k` holds time `k / fps` exactly."""
    out = tmp_path / "run"
    scene = load_scene("demo", overrides=["scene.duration=0.72", "scene.fps=7"],
                       resolution=0.5)
    run(Simulation(scene), out)
    frames = list_frames(out)
    assert len(frames) == 6
    for k, path in enumerate(frames):
        assert float(read_frame(path)["time"]) == k / 7
    log = read_log(out / "log.csv")
    times = np.asarray(log["time"], float)
    assert set(log["dt_limit"]) <= {"dt_max", "speed", "acceleration", "stiffness"}
    assert not np.isclose(times[:, None], np.arange(1, 6) / 7, rtol=0, atol=1e-9).any()
    assert times[-1] >= 5 / 7
