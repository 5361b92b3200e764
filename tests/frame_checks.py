"""Frame-by-frame comparison of two run folders, for the tests of resume and executors."""

import numpy as np

from kazakami.io.frames import list_frames, read_frame


def assert_same_frames(a, b) -> int:
    """Every frame file of run folder `a` has its namesake in `b` with the same arrays, bit for
    bit; returns how many frames there are."""
    fa, fb = list_frames(a), list_frames(b)
    assert [f.name for f in fa] == [f.name for f in fb]
    for x, y in zip(fa, fb):
        p, q = read_frame(x), read_frame(y)
        assert p.keys() == q.keys()
        for k in p:
            np.testing.assert_array_equal(p[k], q[k], err_msg=f"{x.name}: {k}")
    return len(fa)
