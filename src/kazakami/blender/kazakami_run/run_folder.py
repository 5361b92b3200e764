"""What the add-on reads from a kazakami run folder, without bpy: the resolved `scene.toml`
(name, fps, the `[render]` table), the box of the first frame, and the exports in `RUN/export`
(`NAME_NNNN.vdb` per frame, `NAME.usdc`). Runs in Blender's Python and in kazakami's."""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

EXPORT_COMMAND = "kazakami export {run} --format vdb"


class RunFolderError(Exception):
    """A folder the add-on cannot import; the message says what to do."""


@dataclass
class RunFolder:
    path: Path
    name: str  # [scene] name: the stem of the export files
    fps: float  # [render] fps, else [scene] fps, else 30 (as kazakami's renderer)
    render: dict  # the [render] table of the resolved scene.toml
    domain_size: tuple[float, float, float]  # the rounded box [0, L], from the first frame
    volumes: dict[int, Path] = field(default_factory=dict)  # frame number -> NAME_NNNN.vdb
    points: Path | None = None  # NAME.usdc

    @property
    def export_dir(self) -> Path:
        return self.path / "export"

    def missing_exports(self, what: str, command: str) -> RunFolderError:
        return RunFolderError(f"{self.path} has no {what} in {self.export_dir}: run "
                              f"'{command.format(run=self.path)}' first")


def read_run_folder(path) -> RunFolder:
    """The run folder at `path`; `RunFolderError` when it is not one."""
    path = Path(path)
    scene_file = path / "scene.toml"
    if not scene_file.is_file():
        raise RunFolderError(f"{path} is not a kazakami run folder: it has no scene.toml")
    try:
        scene = tomllib.loads(scene_file.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RunFolderError(f"cannot read {scene_file}: {exc}") from None
    render = scene.get("render", {})
    name = str(scene.get("scene", {}).get("name") or path.resolve().name)
    fps = float(render.get("fps") or scene.get("scene", {}).get("fps") or 30.0)
    if not (fps > 0 and math.isfinite(fps)):
        raise RunFolderError(f"bad fps {fps} in {scene_file}")
    run = RunFolder(path, name, fps, render, _domain_size(path))
    pattern = re.compile(rf"^{re.escape(name)}_(\d{{4,}})\.vdb$")  # not NAME_0001.tmpPID.vdb
    if run.export_dir.is_dir():
        for file in run.export_dir.iterdir():
            match = pattern.match(file.name)
            if match:
                run.volumes[int(match.group(1))] = file
        usd = run.export_dir / f"{name}.usdc"
        run.points = usd if usd.is_file() else None
    run.volumes = dict(sorted(run.volumes.items()))
    return run


def _domain_size(path: Path) -> tuple[float, float, float]:
    import numpy as np

    frames = sorted((path / "frames").glob("frame_[0-9][0-9][0-9][0-9][0-9][0-9].npz"))
    if not frames:
        raise RunFolderError(f"{path} has no frames (frames/frame_NNNNNN.npz)")
    try:
        with np.load(frames[0], allow_pickle=False) as frame:
            return tuple(float(v) for v in frame["domain_size"])
    except (OSError, KeyError, ValueError) as exc:
        raise RunFolderError(f"cannot read the box from {frames[0]}: {exc}") from None


def camera_settings(render: dict):
    """The `[render.camera]` table as the object kazakami's `make_camera` reads (attributes);
    a resolved scene.toml lists every key but the unset `position` and `target`."""
    from types import SimpleNamespace

    table = dict(render.get("camera", {}))
    table.setdefault("position", None)
    table.setdefault("target", None)
    return SimpleNamespace(**table)


def camera_pose(camera) -> dict:
    """A kazakami `Camera` (y up) as plain numbers for Blender: eye, forward and up (kazakami
    coordinates), the vertical field of view in degrees, and whether the picture is mirrored
    left-right (`handedness = "left"`, the default: the paper's view)."""
    import numpy as np

    physical_right = np.cross(camera.forward, camera.up)
    return {
        "eye": [float(v) for v in camera.eye],
        "forward": [float(v) for v in camera.forward],
        "up": [float(v) for v in camera.up],
        "fov": math.degrees(2.0 * math.atan(camera.tan_v)),
        "mirrored": bool(np.dot(camera.right, physical_right) < 0),
        "width": int(camera.width),
        "height": int(camera.height),
    }
