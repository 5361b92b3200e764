"""Synthetic frames for tests, the benchmark and the documentation images.

:func:`fireball_frame` makes a buoyant fireball: a hot, young core near the
base of a rising, expanding cloud whose older material has cooled (by
radiation, T ~ T0 (1 + c t)^(-1/3)) and been carried outward and upward,
wrinkled by a smooth random displacement field.  It is not physics, only a
plausible test picture with a realistic temperature spread.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

T_AMBIENT = 288.0
T_FLAME = 1800.0
DOMAIN = (50.0, 20.0, 20.0)


def radius_of(temperature: np.ndarray) -> np.ndarray:
    """Particle radius (N,) for temperature (N,): 0.17 at 288 K, ~0.31 at 1800 K
    (volume proportional to temperature at constant pressure)."""
    return (0.17 * np.cbrt(temperature / T_AMBIENT)).astype(np.float32)


def fireball_frame(
    index: int = 15,
    count: int = 31,
    n: int = 50_000,
    domain=DOMAIN,
    seed: int = 0,
    n_air: int = 0,
) -> dict:
    """Frame ``index`` of ``count`` of a synthetic fireball with ``n`` flame
    particles (plus ``n_air`` ambient air particles at 288 K).  Returns a dict
    in the frame-file format (the arrays of ``frame_NNNNNN.npz``).

    The cloud is made of puffs (Gaussian blobs of particles).  Each puff has
    a birth time; young puffs are hot and sit in the lower core, old puffs
    have cooled and been carried to the outside and top of the cloud.  Later
    frames grow a stem of cooled material down to the ground.
    """
    L = np.asarray(domain, dtype=np.float64)
    s = index / max(count - 1, 1)  # 0 .. 1 over the sequence
    time = 0.1 + 3.0 * s
    rng = np.random.default_rng(seed)  # the same puffs in every frame
    n_puff = 160
    birth = rng.uniform(0.0, 1.0, n_puff)
    direction = rng.normal(size=(n_puff, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    depth = rng.uniform(0.0, 1.0, n_puff)
    size = rng.uniform(0.6, 1.4, n_puff)
    rate = rng.lognormal(0.0, 0.3, n_puff)
    is_stem = np.arange(n_puff) < 24
    stem_h = rng.uniform(0.0, 1.0, n_puff)

    cloud_r = 2.5 + 6.0 * np.sqrt(time / 3.1)
    centre = np.array([0.5 * L[0], 0.9 * cloud_r + 1.2 * time, 0.5 * L[2]])
    age = time * birth**0.8
    rel = age / time
    # Old puffs at the rim, young ones deep inside and low.
    rr = cloud_r * (0.2 + 0.8 * rel**0.5) * (0.45 + 0.55 * depth)
    c = centre + direction * rr[:, None] * np.array([1.15, 0.7, 1.15])
    c[:, 1] += 0.5 * cloud_r * (rel - 0.6)
    sig = cloud_r * 0.2 * size
    # Stem puffs: cooled material in a column under the cloud (grows with time).
    stem_top = max(centre[1] - 0.6 * cloud_r, 0.5)
    c[is_stem, 0] = centre[0] + direction[is_stem, 0] * 0.25 * cloud_r
    c[is_stem, 2] = centre[2] + direction[is_stem, 2] * 0.25 * cloud_r
    c[is_stem, 1] = stem_h[is_stem] * stem_top
    sig[is_stem] *= 0.45 * min(1.0, time / 1.5)
    age[is_stem] = time
    # Cooling: slow while the puff is hot and compact, faster once mixed.
    t_puff = T_AMBIENT + (T_FLAME - T_AMBIENT) * np.exp(-((rate * age / 1.6) ** 1.5))

    weight = sig**3
    weight[is_stem] *= 1.5 * min(1.0, time / 1.5)
    owner = rng.choice(n_puff, size=n, p=weight / weight.sum())
    offset = rng.normal(size=(n, 3))
    p = c[owner] + offset * sig[owner, None]
    # Puff centres are hotter than their edges.
    r2 = np.einsum("ij,ij->i", offset, offset)
    temperature = (T_AMBIENT
                   + (t_puff[owner] - T_AMBIENT) * np.exp(-0.06 * r2) * rng.uniform(0.92, 1.08, n))
    temperature = np.clip(temperature, T_AMBIENT, T_FLAME).astype(np.float32)
    kind = np.ones(n, np.uint8)
    vel = np.zeros((n, 3), np.float32)
    vel[:, 1] = 1.7
    if n_air:
        rng_air = np.random.default_rng(seed + 2)
        p = np.concatenate([p, rng_air.uniform(0, 1, (n_air, 3)) * L])
        temperature = np.concatenate([temperature, np.full(n_air, T_AMBIENT, np.float32)])
        kind = np.concatenate([kind, np.zeros(n_air, np.uint8)])
        vel = np.concatenate([vel, np.zeros((n_air, 3), np.float32)])
    p = np.clip(p, 0.0, L)
    m = len(p)
    return {
        "position": p.astype(np.float32),
        "velocity": vel,
        "temperature": temperature,
        "radius": radius_of(temperature),
        "kind": kind,
        "id": np.arange(m, dtype=np.int64),
        "pending": np.zeros(m, bool),
        "time": np.float64(time),
        "step": np.int64(index * 10),
        "domain_size": L.astype(np.float64),
    }


def write_frame(path, frame: dict) -> Path:
    """Write a frame dict as ``np.savez`` (atomically: temp file + rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **frame)
    tmp.replace(path)
    return path


def write_run(
    out_dir,
    frames: int = 31,
    n: int = 50_000,
    domain=DOMAIN,
    name: str = "synthetic",
    fps: float = 30.0,
    render_toml: str = "",
    seed: int = 0,
) -> Path:
    """Write a synthetic run folder (``scene.toml`` + ``frames/``) and return it."""
    out = Path(out_dir)
    (out / "frames").mkdir(parents=True, exist_ok=True)
    (out / "scene.toml").write_text(f'[scene]\nname = "{name}"\nfps = {fps}\n\n{render_toml}')
    for i in range(frames):
        write_frame(out / "frames" / f"frame_{i:06d}.npz",
                    fireball_frame(i, frames, n, domain, seed))
    return out


def ball(
    centre,
    radius: float,
    n: int,
    temperature: float,
    kind: int = 1,
    seed: int = 0,
    particle_radius: float = 0.3,
) -> dict:
    """``n`` particles filling a ball uniformly: dict of ``position`` (n,3),
    ``temperature`` (n,), ``radius`` (n,), ``kind`` (n,).  Combine with
    :func:`frame_of`."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    p = np.asarray(centre, dtype=np.float64) + d * (radius * rng.uniform(0, 1, (n, 1)) ** (1 / 3))
    return {
        "position": p.astype(np.float32),
        "temperature": np.full(n, temperature, np.float32),
        "radius": np.full(n, particle_radius, np.float32),
        "kind": np.full(n, kind, np.uint8),
    }


def frame_of(*parts: dict, domain=(20.0, 10.0, 10.0), time: float = 0.0, step: int = 0) -> dict:
    """Concatenate particle dicts (see :func:`ball`) into a full frame dict in
    the frame-file format."""
    keys = ("position", "temperature", "radius", "kind")
    out = {k: np.concatenate([p[k] for p in parts]) for k in keys}
    n = len(out["kind"])
    out["velocity"] = np.zeros((n, 3), np.float32)
    out["id"] = np.arange(n, dtype=np.int64)
    out["pending"] = np.zeros(n, bool)
    out["time"] = np.float64(time)
    out["step"] = np.int64(step)
    out["domain_size"] = np.asarray(domain, np.float64)
    return out
