"""A resume checks what it resumes: a readable checkpoint (falling back to the previous one),
the same scene, every frame before the checkpoint."""

import re

import numpy as np

from kazakami.cli import main
from kazakami.io.frames import list_frames, read_frame


def _frames(out):
    return [read_frame(f) for f in list_frames(out)]


def test_an_unreadable_newest_checkpoint_falls_back_to_the_previous(finished_run, run_copy,
                                                                    capsys):
    newest = run_copy / "checkpoints" / "checkpoint_000006.npz"
    newest.write_bytes(newest.read_bytes()[:1000])  # truncated
    assert main(["run", "--resume", str(run_copy), "-q"]) == 0
    err = capsys.readouterr().err
    assert "checkpoint_000006.npz" in err and "resuming from the previous one" in err
    assert "checkpoint_000004.npz" in err
    a, b = _frames(finished_run), _frames(run_copy)
    assert len(a) == len(b) and all(np.array_equal(x["position"], y["position"])
                                    for x, y in zip(a, b))


def test_no_readable_checkpoint_is_bad_input(run_copy, capsys):
    for cp in (run_copy / "checkpoints").glob("*.npz"):
        cp.write_bytes(b"garbage")
    assert main(["run", "--resume", str(run_copy), "-q"]) == 2
    err = capsys.readouterr().err
    assert "no readable checkpoint" in err and "checkpoint_000004.npz" in err


def test_an_edited_scene_is_refused_naming_the_keys(run_copy, capsys):
    scene = run_copy / "scene.toml"
    text = scene.read_text()
    scene.write_text(re.sub(r"fps = 30\.0", "fps = 20.0", text))
    assert main(["run", "--resume", str(run_copy), "-q"]) == 2
    assert "differs from the scene" in capsys.readouterr().err
    scene.write_text(re.sub(r"(?s)size = \[.*?\]", "size = [3.3, 3.0, 3.0]", text))
    assert main(["run", "--resume", str(run_copy), "-q"]) == 2
    assert "(domain.size)" in capsys.readouterr().err


def test_missing_earlier_frames_are_refused(run_copy, capsys):
    (run_copy / "frames" / "frame_000002.npz").unlink()
    assert main(["run", "--resume", str(run_copy), "-q"]) == 2
    assert "frame_000002.npz" in capsys.readouterr().err
    for f in list_frames(run_copy):
        f.unlink()
    assert main(["run", "--resume", str(run_copy), "-q"]) == 2
    assert "frames before the checkpoint" in capsys.readouterr().err


def test_resume_of_nothing_writes_nothing(tmp_path, capsys):
    assert main(["run", "--resume", str(tmp_path / "nothing"), "-q"]) == 2
    assert not (tmp_path / "nothing").exists()
    assert "no such run folder" in capsys.readouterr().err
