"""numba's threading layer under kazakami: OpenMP (or workqueue), never TBB, whose fork handler
hung a later subprocess when a system libtbb was installed (kazakami/__init__.py)."""

from __future__ import annotations

import os
import subprocess
import sys

SCRIPT = """
import numba  # before kazakami, as a user's script or a test helper may
import numpy as np
import kazakami
from kazakami.render.splat import make_grid, splat
splat(np.ones((4, 3), np.float32), np.ones(4), np.ones(4), np.ones(4), make_grid((2, 2, 2), 0.5))
print(numba.threading_layer())
"""


def test_parallel_kernels_do_not_run_on_tbb():
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_THREADING_LAYER")}
    done = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                          env=env, timeout=300, check=True)
    assert done.stdout.split()[-1] in ("omp", "workqueue")
