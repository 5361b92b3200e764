"""Render throughput: seconds per frame at 640x360 for 50,000 flame particles.

Renders frames of a synthetic fireball (kazakami.render.synthetic: a rising,
cooling cloud of puffs whose temperatures spread from ~300 K to 1800 K) and
prints the JIT warm-up time, the median / min / max seconds per frame and a
breakdown of one frame into its stages.

    python benchmarks/render_throughput.py            # cached JIT (normal use)
    python benchmarks/render_throughput.py --cold     # include numba compilation

Options: --particles N (50000), --frames K (7 stages of the fireball),
--repeat R (2 renders per stage), --width/--height (640x360), --threads T.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import harness


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--particles", type=int, default=50_000)
    ap.add_argument("--frames", type=int, default=7, help="fireball stages to render")
    ap.add_argument("--repeat", type=int, default=2, help="renders per stage")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    ap.add_argument(
        "--cold", action="store_true", help="empty numba cache: warm-up includes compiling"
    )
    args = ap.parse_args(argv)

    if args.cold:  # must happen before numba is imported
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="kz-numba-")

    t0 = time.perf_counter()
    import numba
    import numpy as np

    from kazakami.render import RenderSettings, render_frame
    from kazakami.render.camera import make_camera
    from kazakami.render.colormap import ramp_lut
    from kazakami.render.raymarch import BLOCK, march
    from kazakami.render.splat import MARGIN, make_grid, particle_weights, shade, smooth, splat
    from kazakami.render.synthetic import fireball_frame

    t_import = time.perf_counter() - t0
    machine = harness.print_header(f"kazakami render throughput: {args.width}x{args.height}, "
                                   f"{args.particles:,} particles")
    if args.threads:
        numba.set_num_threads(args.threads)

    st = RenderSettings(width=args.width, height=args.height)
    stages = np.linspace(4, 28, args.frames).round().astype(int)
    frames = [fireball_frame(int(i), 31, n=args.particles) for i in stages]

    t0 = time.perf_counter()
    render_frame(frames[0], st)
    t_warm = time.perf_counter() - t0

    per_frame = harness.Timer()
    for f in frames:
        for _ in range(args.repeat):
            with per_frame.measure():
                img = render_frame(f, st)
    assert img.shape == (args.height, args.width, 3)

    # Stage breakdown on the middle frame (median of 3).
    f = frames[len(frames) // 2]
    L = f["domain_size"]
    parts: dict[str, list[float]] = {}
    for _ in range(3):
        t = time.perf_counter()
        grid = make_grid(L, st.voxel_size, MARGIN + st.smoothing)
        cam = make_camera(st.camera, L, st.width, st.height)
        pw = particle_weights(f, st, grid.voxel)
        g = splat(*pw, grid)
        t1 = time.perf_counter()
        smooth(g, grid, pw[0], st.smoothing)
        t2 = time.perf_counter()
        lut, a, b = ramp_lut(st.ramp)
        sh = shade(g, lut, a, b, st.emission, grid, BLOCK)
        t3 = time.perf_counter()
        lo = grid.origin + (sh.lo - 0.5) * grid.voxel
        hi = grid.origin + (sh.hi + 1.5) * grid.voxel
        march(g, sh.occupancy, grid, lo, hi, cam, st.step, st.extinction, st.smoke_color, st.ground)
        t4 = time.perf_counter()
        for k, v in (
            ("splat", t1 - t), ("smooth", t2 - t1), ("shade", t3 - t2), ("march", t4 - t3)
        ):
            parts.setdefault(k, []).append(v)

    n_flame = int((f["kind"] == 1).sum())
    print(f"  {n_flame} flame particles in the middle frame; {numba.get_num_threads()} numba "
          f"threads, layer {numba.threading_layer()}")
    print(f"  grid {grid.shape[0]}x{grid.shape[1]}x{grid.shape[2]} voxels of {st.voxel_size}, "
          f"step {st.step} voxel, smoothing {st.smoothing}")
    print(f"  import: {t_import:.2f} s")
    print(f"  JIT warm-up (first frame, {'compiling' if args.cold else 'from cache'}): "
          f"{t_warm:.2f} s")
    print(f"  per frame over {len(frames)} stages: {per_frame.line(noun='renders')}")
    print("  stages (middle frame, median of 3): "
          + ", ".join(f"{k} {harness.median(v) * 1e3:.0f} ms" for k, v in parts.items()))
    harness.print_footer(machine)
    return 0


if __name__ == "__main__":
    sys.exit(main())
