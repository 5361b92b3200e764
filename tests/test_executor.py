"""Runs and frames on a real Dask cluster: a scheduler and two workers started here as
processes (loopback only, one thread each), a LocalCluster, and the checks around them."""

import json
import os
import subprocess
import sys
import time

import imageio.v3 as iio
import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from frame_checks import assert_same_frames  # noqa: E402

from kazakami import executor as ex  # noqa: E402
from kazakami.cli import main  # noqa: E402
from kazakami.io.checkpoint import list_checkpoints  # noqa: E402
from kazakami.io.frames import list_frames  # noqa: E402

TINY = ["--set", "air.settle=none", "--set", "domain.size=[4.0, 3.0, 4.0]",
        "--set", "explosion[0].position=[2.0, 1.0, 2.0]", "--set", "explosion[0].count=300",
        "--duration", "0.6", "--no-sheets", "-q"]
GRID = ["--vary", "boundary.upwind.c_near=2,3"]
DASK = [sys.executable, "-m", "dask"]
WAIT = 60  # seconds for processes to come up or go


class Cluster:
    """`dask scheduler` and `dask worker` processes on 127.0.0.1, random free ports."""

    def __init__(self, root):
        self.root = root
        self.env = {**os.environ, "KAZAKAMI_CACHE": str(root / "settle-cache")}
        self.procs = {}
        self.client = None
        scheduler_file = root / "scheduler.json"
        self._start("scheduler", [*DASK, "scheduler", "--host", "127.0.0.1", "--port", "0",
                                  "--no-dashboard", "--scheduler-file", str(scheduler_file)])
        deadline = time.time() + WAIT
        while not scheduler_file.exists():
            assert time.time() < deadline and self.procs["scheduler"].poll() is None, \
                (root / "scheduler.log").read_text()
            time.sleep(0.05)
        self.address = json.loads(scheduler_file.read_text())["address"]
        self.client = distributed.Client(self.address, timeout=WAIT)

    def _start(self, name, cmd):
        with open(self.root / f"{name}.log", "wb") as log:
            self.procs[name] = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                                env=self.env)

    def start_worker(self, name, prefix=()):
        self._start(name, [*prefix, *DASK, "worker", self.address, "--host", "127.0.0.1",
                           "--nthreads", "1", "--no-nanny", "--no-dashboard", "--name", name,
                           "--local-directory", str(self.root / f"{name}-scratch")])

    def workers(self) -> dict:
        """{name: address} of the workers the scheduler knows."""
        info = self.client.scheduler_info(n_workers=-1)["workers"]
        return {str(w["name"]): address for address, w in info.items()}

    def wait_for(self, names):
        deadline = time.time() + WAIT
        while sorted(self.workers()) != sorted(names):
            assert time.time() < deadline, f"workers {sorted(self.workers())}, not {names}"
            time.sleep(0.05)

    def kill(self, name):
        proc = self.procs.pop(name)
        proc.kill()  # SIGKILL: no goodbye to the scheduler
        proc.wait(timeout=WAIT)

    def close(self):
        if self.client is not None:
            self.client.close()
        for name in list(self.procs):
            self.kill(name)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    c = None
    try:
        c = Cluster(tmp_path_factory.mktemp("cluster"))
        for name in ("w0", "w1"):
            c.start_worker(name)
        c.wait_for(["w0", "w1"])
        yield c
    finally:
        if c is not None:
            c.close()


@pytest.fixture(scope="module")
def swept(cluster, tmp_path_factory):
    """A 4-run sweep (2 values x 2 seeds) on the cluster, given by its address."""
    out = tmp_path_factory.mktemp("swept") / "sweep"
    args = ["sweep", "demo", *GRID, "--seeds", "2", "-o", str(out), *TINY]
    return out, args, _main(args + ["--scheduler", cluster.address])


def _main(args):
    """`main(args)` with what it wrote to stderr."""
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        status = main(args)
    return status, err.getvalue()


def test_a_sweep_runs_end_to_end_on_a_cluster(swept):
    out, _, (status, err) = swept
    assert status == 0, err
    assert "4 runs: 4 new (on workers w0 (" in err and "w1 (" in err
    names = ["c_near=2,seed=1", "c_near=2,seed=2", "c_near=3,seed=1", "c_near=3,seed=2"]
    assert sorted(p.name for p in (out / "runs").iterdir()) == names
    for name in names:
        summary = json.loads((out / "runs" / name / "summary.json").read_text())
        assert summary["frames"] == 18 and not summary["interrupted"]
        scene = (out / "runs" / name / "scene.toml").read_text()
        assert f"c_near = {name[7]}.0" in scene and f"seed = {name[-1]}" in scene
    table = (out / "report" / "sweep.csv").read_text().splitlines()
    assert table[0].startswith("boundary.upwind.c_near,seeds,backflow_mean,backflow_sd")
    assert [row.split(",")[:2] for row in table[1:]] == [["2", "2"], ["3", "2"]]
    report = (out / "report" / "report.md").read_text()
    assert "## The sweep: one row per combination" in report and "| 3 | 2 | " in report
    assert not (out / ex.PROBE_FILE).exists()


def test_a_second_call_reuses_every_run(swept, cluster):
    out, args, _ = swept
    stamps = {p: p.stat().st_mtime_ns for p in (out / "runs").glob("*/frames/*.npz")}
    status, err = _main(args + ["--scheduler", cluster.address])
    assert status == 0, err
    assert "4 runs: 4 reused" in err
    assert len(stamps) == 4 * 19 and all(p.stat().st_mtime_ns == t for p, t in stamps.items())


def test_a_killed_worker_loses_no_run(cluster, tmp_path):
    """SIGKILL the worker in the middle of a run: the other worker resumes the run from its
    newest checkpoint, and every frame equals that of an uninterrupted run."""
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "kazakami.cli", "sweep", "demo", "-o", str(out),
           "--scheduler", cluster.address, *TINY, "--duration", "3",
           "--set", "output.checkpoint_every=3"]
    run = out / "runs" / "seed=1"
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=cluster.env, text=True)
    victim = None
    try:
        deadline = time.time() + WAIT
        while len(list_frames(run)) < 7:
            assert time.time() < deadline and proc.poll() is None, proc.communicate()
            time.sleep(0.02)
        busy = [a for a, keys in cluster.client.processing().items() if keys]
        victim = next(n for n, a in cluster.workers().items() if a in busy)
        resume_point = int(list_checkpoints(run)[-1].stem.split("_")[1])
        kept = {p: p.stat().st_mtime_ns for p in list_frames(run)[:resume_point + 1]}
        cluster.kill(victim)
        assert not (run / "summary.json").exists()  # killed mid-run
        _, err = proc.communicate(timeout=3 * WAIT)
    finally:
        if proc.poll() is None:
            proc.kill()
        if victim is not None:  # the cluster whole again for the other tests
            cluster.start_worker(victim)
            cluster.wait_for(["w0", "w1"])
    assert proc.returncode == 0, err
    survivor = ({"w0", "w1"} - {victim}).pop()
    assert f"1 run: 1 new (on workers {survivor} (1))" in err
    assert len(kept) >= 4 and all(p.stat().st_mtime_ns == t for p, t in kept.items())
    reference = tmp_path / "uninterrupted"
    assert main(["run", str(run / "scene.toml"), "-o", str(reference), "-q"]) == 0
    assert assert_same_frames(run, reference) > 1


def test_an_experiment_on_a_cluster(cluster, tmp_path):
    out = tmp_path / "fig8"
    status, err = _main(["experiment", "fig8", "-o", str(out), "--resolution", "0.1",
                         "--duration", "0.2", "--no-sheets", "-q",
                         "--scheduler", cluster.address])
    assert status == 0, err
    assert "4 runs: 4 new (on workers" in err
    assert (out / "report" / "report.md").read_text().count("| fig8") >= 4


def test_frames_render_on_a_cluster_as_they_do_here(swept, cluster, tmp_path):
    import shutil

    here, there = tmp_path / "here", tmp_path / "there"
    shutil.copytree(swept[0] / "runs" / "c_near=2,seed=1", here)
    shutil.copytree(here, there)
    look = ["--width", "48", "--height", "32", "--frames", "0:8", "--no-movie", "-q"]
    assert main(["render", str(here), *look]) == 0
    assert main(["render", str(there), *look, "--scheduler", cluster.address]) == 0
    pngs = sorted(p.name for p in (here / "render").glob("*.png"))
    assert len(pngs) == 8 and pngs == sorted(p.name for p in (there / "render").glob("*.png"))
    for name in pngs:
        np.testing.assert_array_equal(iio.imread(here / "render" / name),
                                      iio.imread(there / "render" / name))


def test_a_task_gets_its_hosts_cores_shared_among_the_workers_there(cluster):
    import numba
    from dask.system import CPU_COUNT

    with ex.DaskCluster(address=cluster.address) as dask:
        [outcome] = dask.run([ex.Task("threads", numba.get_num_threads, ())], progress=False)
    assert outcome.error is None and outcome.where in ("w0", "w1")
    assert outcome.result == max(1, CPU_COUNT // 2)  # two one-thread workers on this host


def test_a_worker_that_cannot_see_the_folder_fails_the_submission(cluster, tmp_path):
    """A third worker in its own mount namespace, with an empty tmpfs over this test's
    folder: it runs, but does not see the files the others see."""
    hide = ["unshare", "--mount", "--propagation", "private", "sh", "-c",
            f'mount -t tmpfs tmpfs "{tmp_path}" && exec "$0" "$@"']
    if subprocess.run([*hide, "true"], capture_output=True).returncode != 0:
        pytest.skip("needs unshare --mount and tmpfs (root or user namespaces)")
    cluster.start_worker("blind", prefix=hide)
    try:
        cluster.wait_for(["w0", "w1", "blind"])
        out = tmp_path / "sweep"
        status, err = _main(["sweep", "demo", "-o", str(out), *TINY,
                             "--scheduler", cluster.address])
    finally:
        cluster.kill("blind")
        cluster.wait_for(["w0", "w1"])
    assert status == 2
    assert len(err.strip().splitlines()) == 1
    assert f"(blind) cannot see {out}: the run folders must be on storage every worker" in err
    assert not out.exists()


def test_a_local_cluster_gives_the_same_runs(swept, tmp_path):
    out = tmp_path / "sweep"
    status, err = _main(["sweep", "demo", *GRID, "-o", str(out), *TINY, "--dask", "2"])
    assert status == 0, err
    assert "2 runs: 2 new (on workers" in err
    for name in ("c_near=2,seed=1", "c_near=3,seed=1"):
        assert assert_same_frames(out / "runs" / name, swept[0] / "runs" / name) > 1


def test_without_the_extra_the_flags_say_what_to_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    for flags in (["--scheduler", "tcp://127.0.0.1:8786"], ["--dask", "2"]):
        assert main(["sweep", "demo", "-o", str(tmp_path / "x"), *TINY, *flags]) == 2
        err = capsys.readouterr().err
        assert err == (f"kazakami: error: {flags[0]} needs dask.distributed, an optional "
                       "extra: pip install 'kazakami[dask]'\n")
    assert not (tmp_path / "x").exists()


def test_no_scheduler_at_the_address(monkeypatch, tmp_path, capsys):
    import socket

    with socket.socket() as s:  # a free port that nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(ex, "CONNECT_TIMEOUT", 2)
    out = tmp_path / "x"
    assert main(["sweep", "demo", "-o", str(out), *TINY,
                 "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kazakami: error: --scheduler tcp://127.0.0.1:{port}: cannot reach "
                          "the scheduler")
    assert not out.exists()
