"""VTK for ParaView: one `.vtp` (XML PolyData) per frame, `NAME_0000.vtp`, ..., and the
collection `NAME.pvd` that lists them with their simulated times.

Each particle is a point with a vertex cell (ParaView shows it without a filter); point data
arrays `velocity` (3 components), `temperature`, `radius` (float32), `kind` (uint8), `id`
(int64). Binary, zlib-compressed.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..io.atomic import atomic_open, atomic_path
from .errors import require
from .source import RunFrames, frame_file

ARRAYS = ("velocity", "temperature", "radius", "kind", "id")


def _polydata(frame):
    from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData

    n = len(frame)
    points = vtkPoints()
    points.SetData(numpy_to_vtk(np.ascontiguousarray(frame["position"], np.float32), deep=True))
    cells = vtkCellArray()
    cells.SetData(numpy_to_vtkIdTypeArray(np.arange(n + 1, dtype=np.int64), deep=True),
                  numpy_to_vtkIdTypeArray(np.arange(n, dtype=np.int64), deep=True))
    poly = vtkPolyData()
    poly.SetPoints(points)
    poly.SetVerts(cells)
    for name in ARRAYS:
        array = numpy_to_vtk(np.ascontiguousarray(frame[name]), deep=True)
        array.SetName(name)
        poly.GetPointData().AddArray(array)
    return poly


def write_vtk(run: RunFrames, out_dir: Path, progress: bool = True) -> list[Path]:
    """Write one `.vtp` per frame and `NAME.pvd` into `out_dir`; return their paths (the
    collection last)."""
    require("vtkmodules", "vtk", "vtk")
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter

    written = []
    collection = ET.Element("VTKFile", type="Collection", version="0.1")
    datasets = ET.SubElement(collection, "Collection")
    for frame in run.progress("vtk", progress):
        path = frame_file(out_dir, run.name, frame.number, ".vtp")
        writer = vtkXMLPolyDataWriter()
        writer.SetInputData(_polydata(frame))
        writer.SetDataModeToAppended()
        writer.SetCompressorTypeToZLib()
        with atomic_path(path) as tmp:
            writer.SetFileName(str(tmp))
            if not writer.Write():
                raise OSError(f"vtk could not write {tmp}")
        ET.SubElement(datasets, "DataSet", timestep=repr(frame.time), part="0", file=path.name)
        written.append(path)
    pvd = out_dir / f"{run.name}.pvd"
    with atomic_open(pvd) as f:
        ET.ElementTree(collection).write(f, xml_declaration=True, encoding="utf-8")
    return [*written, pvd]
