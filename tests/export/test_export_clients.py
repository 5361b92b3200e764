"""OpenVDB's `vdb_print` reads each VDB, vtk's XML readers read the .vtp files and the .pvd."""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest

from kazakami.export.source import open_run
from kazakami.export.vdb import DENSITY_FLOOR, flame_fields
from kazakami.io.frames import list_frames, read_frame
from kazakami.io.run_reader import read_run


def _frames(run_dir):
    return {int(p.stem[-6:]): read_frame(p) for p in list_frames(run_dir)}


def _grids(text: str) -> dict[str, dict]:
    """`vdb_print -l` -> grid name -> type, active voxel count, min, max."""
    grids = {}
    for block in text.split("Name: ")[1:]:
        name = block.split()[0]
        grab = {k: re.search(rf"{k}:\s+(.+)", block).group(1).strip()
                for k in ("Type", "Number of active voxels", "Min value", "Max value")}
        grids[name] = grab
    return grids


def _numbers(text: str) -> np.ndarray:
    return np.array([float(v) for v in re.findall(r"-?[\d.]+(?:e[-+]?\d+)?", text)])


def test_vdb_print_reads_the_grids_we_splatted(run_dir, exported, vdb_print):
    settings = read_run(run_dir).settings
    source = open_run(run_dir)
    frames = _frames(run_dir)
    checked = 0
    for path in exported["vdb"]:
        frame = frames[int(path.stem[-4:])]
        out = subprocess.run([vdb_print, "-l", str(path)], capture_output=True, text=True,
                             timeout=60, check=True).stdout
        grids = _grids(out)
        assert set(grids) == {"density", "temperature", "velocity"}
        assert grids["velocity"]["Type"] == "Tree_vec3s_5_4_3"
        assert grids["density"]["Type"] == grids["temperature"]["Type"] == "Tree_float_5_4_3"
        points = source.read(int(path.stem[-4:]))
        _, density, temperature, _ = flame_fields(points, settings.voxel_size,
                                                  settings.smoothing)
        active = density >= DENSITY_FLOOR
        voxels = int(grids["density"]["Number of active voxels"].replace(",", ""))
        assert voxels == np.count_nonzero(active)
        if voxels:
            checked += 1
            assert _numbers(grids["density"]["Max value"])[0] == pytest.approx(
                density[active].max(), rel=1e-5)
            t_min, t_max = (_numbers(grids["temperature"][k])[0] for k in ("Min value",
                                                                           "Max value"))
            assert t_min == pytest.approx(temperature[active].min(), rel=1e-5)
            assert t_max == pytest.approx(temperature[active].max(), rel=1e-5)
            flames = frame["temperature"][frame["kind"] == 1]
            assert flames.min() - 1 <= t_min <= t_max <= flames.max() + 1  # means of flames
    assert checked >= 3  # frames with flames were compared, not only empty ones


def test_vtk_xml_readers_read_the_arrays_and_the_times(run_dir, exported):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader
    from vtkmodules.vtkIOXMLParser import vtkXMLDataParser

    frames = _frames(run_dir)
    *vtps, pvd = exported["vtk"]
    parser = vtkXMLDataParser()
    parser.SetFileName(str(pvd))
    assert parser.Parse() == 1
    root = parser.GetRootElement()
    assert root.GetName() == "VTKFile" and root.GetAttribute("type") == "Collection"
    collection = root.FindNestedElementWithName("Collection")
    entries = [collection.GetNestedElement(i)
               for i in range(collection.GetNumberOfNestedElements())]
    assert [e.GetAttribute("file") for e in entries] == [p.name for p in vtps]
    for entry, vtp in zip(entries, vtps):
        frame = frames[int(vtp.stem[-4:])]
        assert float(entry.GetAttribute("timestep")) == pytest.approx(float(frame["time"]))
        reader = vtkXMLPolyDataReader()
        reader.SetFileName(str(vtp))
        reader.Update()
        poly = reader.GetOutput()
        keep = (frame["kind"] == 1) | ((frame["kind"] == 0) & ~frame["pending"])
        assert poly.GetNumberOfPoints() == np.count_nonzero(keep)
        assert poly.GetNumberOfVerts() == np.count_nonzero(keep)
        np.testing.assert_array_equal(vtk_to_numpy(poly.GetPoints().GetData()),
                                      frame["position"][keep])
        data = poly.GetPointData()
        for name in ("velocity", "temperature", "radius", "kind", "id"):
            np.testing.assert_array_equal(vtk_to_numpy(data.GetArray(name)), frame[name][keep])
    with_air = [f for f in frames.values() if not f["flames_only"]]
    assert len(with_air) == 3  # frames 0, 2, 4 ([output] air_every = 2) carried the air
