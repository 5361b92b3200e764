"""One run per folder (a lock), and a `--force` that loses nothing: the earlier run comes back
after a failure, a Ctrl-C, a SIGTERM or a SIGKILL before the new run's first frame."""

import json
import subprocess
import sys

import pytest
from robustness_helpers import (
    SIGINT,
    SIGKILL,
    SIGTERM,
    kazakami,
    snapshot,
    start,
    stop,
    tiny_scene,
    wait_for,
)

from kazakami.cli import main
from kazakami.io.lock import LOCK_NAME, RunLock
from kazakami.io.output_folder import MOVED, REPLACED

# a settle long enough to signal into: the disordered start of a 6^3 box, not cached (seeds)
SLOW_SETTLE = ["--set", "domain.size=[6.0, 6.0, 6.0]", "--set", "air.settle=fire",
               "--set", "air.packing=disordered"]


def test_a_failing_force_run_leaves_the_earlier_run(run_copy, capsys):
    before = snapshot(run_copy)
    scene = run_copy.parent / "tiny.toml"
    tiny_scene(run_copy.parent)
    assert main(["run", str(scene), "-o", str(run_copy), "-q", "--force",
                 "--set", "scene.seed=-5"]) == 2
    assert "scene.seed" in capsys.readouterr().err
    assert snapshot(run_copy) == before


@pytest.mark.parametrize("signum, status", [(SIGINT, 130), (SIGTERM, 143)])
def test_a_force_run_stopped_in_its_settle_restores_the_earlier_run(run_copy, signum, status):
    before = snapshot(run_copy)
    proc = start("run", tiny_scene(run_copy.parent), "-o", run_copy, "-q", "--force",
                 *SLOW_SETTLE, "--set", f"scene.seed={10 + signum}")
    wait_for(run_copy / REPLACED / MOVED, proc)
    code, err = stop(proc, signum)
    assert code == status, err
    assert "earlier run is back in place" in err and "Traceback" not in err
    assert snapshot(run_copy) == before


def test_a_killed_force_run_is_undone_by_the_next_command(run_copy):
    before = snapshot(run_copy)
    proc = start("run", tiny_scene(run_copy.parent), "-o", run_copy, "-q", "--force",
                 *SLOW_SETTLE, "--set", "scene.seed=31")
    wait_for(run_copy / REPLACED / MOVED, proc)
    assert stop(proc, SIGKILL)[0] == -SIGKILL
    assert (run_copy / REPLACED).exists()  # the earlier run is aside, the lock left behind
    code, err = kazakami("run", "--resume", run_copy, "-q")
    assert code == 0, err
    assert "stale lock" in err and "restored the earlier run" in err
    after = snapshot(run_copy)
    assert {k: v for k, v in after.items() if k.startswith("frames/")} == {
        k: v for k, v in before.items() if k.startswith("frames/")}
    assert not (run_copy / REPLACED).exists() and not (run_copy / LOCK_NAME).exists()


def test_a_force_run_replaces_once_it_has_started(run_copy):
    old = snapshot(run_copy)
    assert main(["run", str(tiny_scene(run_copy.parent)), "-o", str(run_copy), "-q", "--force",
                 "--set", "explosion[0].velocity=[0, 3, 0]"]) == 0
    new = snapshot(run_copy)
    assert new["frames/frame_000006.npz"] != old["frames/frame_000006.npz"]
    assert not any(k.startswith(".kazakami") for k in new)


def test_a_second_run_into_a_folder_in_use_is_refused(finished_run, tmp_path):
    out = tmp_path / "busy"
    out.mkdir()
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from kazakami.io.lock import RunLock\n"
         f"with RunLock({str(out)!r}):\n    print('held', flush=True); time.sleep(600)"],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        code, err = kazakami("run", tiny_scene(tmp_path), "-o", out, "-q")
        assert code == 2
        assert f"pid {holder.pid} on " in err and "started 20" in err
        assert not (out / "frames").exists()
    finally:
        holder.kill()
        holder.wait()
    # the holder was killed: its lock is stale now, and taken over
    code, err = kazakami("run", tiny_scene(tmp_path), "-o", out, "-q")
    assert code == 0, err
    assert "stale lock" in err


def test_the_lock_names_its_holder_in_process(tmp_path):
    with RunLock(tmp_path, "run"):
        info = json.loads((tmp_path / LOCK_NAME).read_text())
        with pytest.raises(ValueError, match=f"pid {info['pid']} on {info['host']}"):
            RunLock(tmp_path).__enter__()
    assert not (tmp_path / LOCK_NAME).exists()


def test_temporaries_of_dead_processes_are_removed(run_copy):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    litter = run_copy / "frames" / f"frame_000009.npz.tmp{dead}"
    litter.write_bytes(b"half a frame")
    assert main(["run", "--resume", str(run_copy), "-q"]) == 0
    assert not litter.exists()
