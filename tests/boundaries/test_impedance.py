"""The face impedance of the "farfield" upwind variant: its kernel, its running means, and a
restart that keeps them."""

import numpy as np
import pytest

from kazakami.boundaries.impedance import FaceImpedance
from kazakami.particles import Particles
from kazakami.physics.terms import face_impedance

BOX = np.array([6.0, 4.0, 5.0])
FACES = [0, 1, 3, 5]  # x-, x+, y+, z+


def _gas(n=5000, seed=3):
    rng = np.random.default_rng(seed)
    p = Particles()
    p.add(rng.uniform(-0.05, 1.05, (n, 3)) * BOX, velocity=rng.normal(size=(n, 3)),
          kind=rng.integers(0, 3, n).astype(np.uint8), pending=rng.random(n) < 0.1)
    return p


def _impedance(**kw):
    args = dict(spacing=0.3, c_sound=10.0, patch=1.5, time=0.5, wind=(0.4, 0.0, -0.2))
    return FaceImpedance(FACES, BOX, **{**args, **kw})


def test_kernel_against_a_slow_reference():
    """Each marked face pushes along its inward normal by `terms.face_impedance` of the
    inward velocity minus its patch's mean; pending and wall particles get nothing."""
    p, imp = _gas(), _impedance()
    imp.means[:] = np.random.default_rng(1).normal(size=len(imp.means))
    acc = np.random.default_rng(2).normal(size=(p.n, 3))
    want = acc.copy()
    for k in range(p.n):
        if p.kind[k] == 2 or p.pending[k]:
            continue
        for f in FACES:
            a, sign = f // 2, (1.0 if f % 2 == 0 else -1.0)
            t1, t2 = [t for t in range(3) if t != a]
            d_b = p.position[k, a] if f % 2 == 0 else BOX[a] - p.position[k, a]
            i = min(max(int(p.position[k, t1] / 1.5), 0), imp.dims[f, 0] - 1)
            j = min(max(int(p.position[k, t2] / 1.5), 0), imp.dims[f, 1] - 1)
            mean = imp.means[imp.offsets[f] + i * imp.dims[f, 1] + j]
            want[k, a] += sign * face_impedance(sign * p.velocity[k, a] - mean, d_b, 0.3, 10.0)
    before = acc.copy()
    imp.add_to(p, acc)
    assert np.allclose(acc, want, rtol=0, atol=1e-12)
    assert np.any(acc != before, axis=1).sum() > 300  # many rows lie within a layer of a face


def test_means_start_at_the_far_field_wind_and_follow_the_flow():
    """A patch's mean starts at the wind's inward component and moves toward the mean inward
    velocity of its layer by `dt / impedance_time` per step: a steady flow through the face
    ends up unresisted. A patch without particles keeps its mean."""
    imp = _impedance()
    x_minus = imp.means[imp.offsets[0]: imp.offsets[1]]
    x_plus = imp.means[imp.offsets[1]: imp.offsets[1] + imp.dims[1].prod()]
    assert (x_minus == 0.4).all() and (x_plus == -0.4).all()  # wind +0.4 along x
    # a slab of gas leaving through x+ at 1.5, in the layer of only some patches
    p = Particles()
    pos = np.column_stack([np.full(50, BOX[0] - 0.1), np.linspace(0.1, 2.9, 50),
                           np.full(50, 0.7)])
    p.add(pos, velocity=np.array([1.5, 0.0, 0.0]))
    rows = np.arange(p.n)
    imp.update(p, rows, dt=0.1)  # one step: a fifth of the way (dt / time = 0.2)
    covered = np.zeros(imp.dims[1], bool)
    covered[:2, 0] = True  # y in [0, 3), z in [0, 1.5)
    assert np.allclose(x_plus.reshape(imp.dims[1])[covered], -0.4 + 0.2 * (-1.5 + 0.4))
    assert (x_plus.reshape(imp.dims[1])[~covered] == -0.4).all()
    for _ in range(200):
        imp.update(p, rows, dt=0.1)
    assert np.allclose(x_plus.reshape(imp.dims[1])[covered], -1.5)
    acc = np.zeros((p.n, 3))
    imp.add_to(p, acc)
    assert np.abs(acc).max() < 1e-9  # the steady outflow is no longer resisted


def test_a_sudden_outflow_is_pushed_back():
    imp = _impedance(wind=(0.0, 0.0, 0.0))
    p = Particles()
    p.add([[0.05, 2.0, 2.5]], velocity=[[-2.0, 0.0, 0.0]])  # leaving through x-
    acc = np.zeros((1, 3))
    imp.add_to(p, acc)
    assert acc[0, 0] == pytest.approx(2 * 10.0 / 0.3 * (1 - 0.05 / 0.3) * 2.0)
    assert acc[0, 1] == acc[0, 2] == 0.0


def test_farfield_resume_keeps_the_means(tmp_path):
    """The means are part of a checkpoint: a resumed run gives the same frames."""
    from kazakami.cli import main
    from kazakami.io.frames import list_frames, read_frame

    def run(name):
        out = tmp_path / name
        args = ["run", "demo", "-o", str(out), "-q", "--set", "air.settle=none", "--set",
                "domain.size=[4.0, 3.0, 4.0]", "--set", "explosion[0].position=[2.0, 1.0, 2.0]",
                "--set", "explosion[0].count=300", "--set", "output.checkpoint_every=2",
                "--set", "boundary.upwind.variant='farfield'", "--duration", "0.2"]
        assert main(args) == 0
        return [read_frame(f) for f in list_frames(out)]

    whole = run("whole")
    out = tmp_path / "cut"
    run("cut")
    # a kill after frame 4: later frames and checkpoints as if never written
    for f in list_frames(out)[5:]:
        f.unlink()
    for c in sorted((out / "checkpoints").glob("*.npz")):
        if int(c.stem.split("_")[1]) > 4:
            c.unlink()
    assert (out / "checkpoints" / "checkpoint_000004.npz").exists()
    assert main(["run", "--resume", str(out), "-q"]) == 0
    resumed = [read_frame(f) for f in list_frames(out)]
    assert len(resumed) == len(whole) == 7
    assert all(np.array_equal(a["position"], b["position"]) for a, b in zip(whole, resumed))
