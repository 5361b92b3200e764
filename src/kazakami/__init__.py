"""kazakami (風上, "upwind"): explosion animations with a particle method and the upwind
inflow boundary condition of Takeshita et al.

    >>> import kazakami
    >>> scene = kazakami.load_scene("demo", overrides=["scene.duration=0.5"])
    >>> sim = kazakami.Simulation(scene)
    >>> record = sim.step()
    >>> summary = sim.run("runs/demo")
"""

__version__ = "0.1.0"

from .scene import Scene, SceneError, load_scene
from .simulation import Simulation

__all__ = ["Scene", "SceneError", "Simulation", "__version__", "load_scene"]
