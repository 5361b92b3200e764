"""kazakami (風上, "upwind"): explosion animations with a particle method and the upwind
inflow boundary condition of Takeshita et al.

    >>> import kazakami
    >>> scene = kazakami.load_scene("demo", overrides=["scene.duration=0.5"])
    >>> sim = kazakami.Simulation(scene)
    >>> record = sim.step()
    >>> summary = kazakami.run(sim, "runs/demo")

The names below are imported on first use, so that `kazakami.cli` starts (and answers a
Ctrl-C) before numba and pydantic have loaded.
"""

import os
import sys

__version__ = "0.1.0"

# numba prefers Intel TBB for its parallel kernels when a libtbb is installed (Debian's
# libopenvdb-tools brings one), and its TBB fork handler can then hang the next subprocess
# forever (numba/numba#5983: a movie's ffmpeg hung the test suite here). OpenMP first, as
# numba chooses where there is no TBB; applied at once if numba was imported before kazakami
# (it takes effect unless a parallel kernel has already run).
os.environ.setdefault("NUMBA_THREADING_LAYER_PRIORITY", "omp workqueue tbb")
if "numba" in sys.modules:
    sys.modules["numba"].core.config.reload_config()

_EXPORTS = {"Scene": "scene", "SceneError": "scene", "load_scene": "scene",
            "Simulation": "simulation", "run": "runner", "resume_simulation": "runner"}

__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name: str):
    """The public names, imported on first use: `import kazakami` loads neither numba nor
    pydantic."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'kazakami' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
