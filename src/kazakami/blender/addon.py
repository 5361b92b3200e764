"""The Blender add-on `kazakami_run` as Blender installs it: the extension folder of this
package plus, in `vendor/`, copies of the two kazakami modules it runs inside Blender (the
camera's framing, `render/camera.py`, and the docs' volume recipe, `export/blender_volume.py`),
so that kazakami keeps one copy of each. `kazakami blender-addon -o FILE.zip` writes the zip.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
from pathlib import Path

from ..io.atomic import atomic_path

PACKAGE = Path(__file__).resolve().parent / "kazakami_run"
KAZAKAMI = Path(__file__).resolve().parents[1]
VENDORED = {  # name in vendor/ -> kazakami's module
    "camera.py": KAZAKAMI / "render" / "camera.py",
    "blender_volume.py": KAZAKAMI / "export" / "blender_volume.py",
}
# camera.py imports CameraSettings for a type hint only (under TYPE_CHECKING); the add-on
# passes the [render.camera] table as attributes (run_folder.camera_settings)


def write_addon(folder) -> Path:
    """Write the add-on's package into `folder/kazakami_run`; return that path."""
    target = Path(folder) / PACKAGE.name
    shutil.copytree(PACKAGE, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
                    dirs_exist_ok=True)
    vendor = target / "vendor"
    vendor.mkdir(exist_ok=True)
    (vendor / "__init__.py").write_text('"""Copies of kazakami modules (addon.py)."""\n')
    for name, source in VENDORED.items():
        shutil.copyfile(source, vendor / name)
    return target


def write_addon_zip(path) -> Path:
    """Write the installable zip (Blender 4.2+: Edit > Preferences > Get Extensions > Install
    from Disk) to `path`: the manifest at the top of the archive, as Blender expects."""
    path = Path(path)
    with tempfile.TemporaryDirectory() as tmp:
        package = write_addon(tmp)
        with atomic_path(path) as partial, zipfile.ZipFile(partial, "w",
                                                           zipfile.ZIP_DEFLATED) as archive:
            for file in sorted(package.rglob("*")):
                if file.is_file():
                    archive.write(file, file.relative_to(package).as_posix())
    return path
