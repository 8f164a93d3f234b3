"""Independent readers for files written by msml-geom: prints what meshio or VTK read, as JSON, so the Rust
integration test (crates/msml-geom/tests/io_clients.rs) can compare it with the data it wrote.

usage: meshio_check.py READER:FILE [READER:FILE ...]
  READER is `meshio` (meshio.read; .avs for UCD data) or `vtk` (the VTK Python package's own readers).
Output: one JSON list with, per file, {"file", "reader", "points", "cells": [[type, [ids...]], ...] in cell order,
"point_data"/"cell_data": {name: {"dtype", "ncomp", "values"}}, and for images "dims", "origin", "spacing"}.
Exits non-zero (with the reason on stderr) when a file cannot be read."""
import json
import sys

import numpy as np


def arr(a):
    a = np.asarray(a)
    ncomp = 1 if a.ndim == 1 else int(np.prod(a.shape[1:]))
    return {"dtype": a.dtype.name, "ncomp": ncomp, "values": a.reshape(-1).tolist()}


def with_meshio(path):
    import meshio

    m = meshio.read(path)
    cells = []
    for block in m.cells:
        for c in block.data:
            cells.append([block.type, [int(i) for i in c]])
    cell_data = {}
    for name, blocks in m.cell_data.items():
        cell_data[name] = arr(np.concatenate([np.asarray(b) for b in blocks]) if blocks else np.zeros(0))
    return {
        "points": np.asarray(m.points, dtype=float).tolist(),
        "cells": cells,
        "point_data": {k: arr(v) for k, v in m.point_data.items()},
        "cell_data": cell_data,
    }


def with_vtk(path):
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    ext = path.rsplit(".", 1)[-1].lower()
    reader = {
        "vtp": vtk.vtkXMLPolyDataReader,
        "vtu": vtk.vtkXMLUnstructuredGridReader,
        "vti": vtk.vtkXMLImageDataReader,
        "pvtu": vtk.vtkXMLPUnstructuredGridReader,
        "vtk": vtk.vtkDataSetReader,
        "stl": vtk.vtkSTLReader,
    }[ext]()
    reader.SetFileName(path)
    reader.Update()
    if hasattr(reader, "GetErrorCode") and reader.GetErrorCode() != 0:
        raise SystemExit(f"{path}: VTK reader error code {reader.GetErrorCode()}")
    ds = reader.GetOutput()
    if ds is None:
        raise SystemExit(f"{path}: VTK read nothing")

    def attrs(fd):
        out = {}
        for i in range(fd.GetNumberOfArrays()):
            a = fd.GetArray(i)
            if a is None:
                continue
            v = vtk_to_numpy(a)
            out[a.GetName()] = {"dtype": v.dtype.name, "ncomp": a.GetNumberOfComponents(), "values": v.reshape(-1).tolist()}
        return out

    res = {"point_data": attrs(ds.GetPointData()), "cell_data": attrs(ds.GetCellData())}
    if isinstance(ds, vtk.vtkImageData):
        res["dims"] = list(ds.GetDimensions())
        res["origin"] = list(ds.GetOrigin())
        res["spacing"] = list(ds.GetSpacing())
        res["points"] = []
        res["cells"] = []
        return res
    pts = ds.GetPoints()
    res["points"] = vtk_to_numpy(pts.GetData()).astype(float).tolist() if pts is not None else []
    if pts is not None:
        res["points_dtype"] = vtk_to_numpy(pts.GetData()).dtype.name
    cells = []
    ids = vtk.vtkIdList()
    for i in range(ds.GetNumberOfCells()):
        ds.GetCellPoints(i, ids)
        cells.append([int(ds.GetCellType(i)), [ids.GetId(k) for k in range(ids.GetNumberOfIds())]])
    res["cells"] = cells
    return res


def main(args):
    out = []
    for spec in args:
        reader, path = spec.split(":", 1)
        try:
            r = with_meshio(path) if reader == "meshio" else with_vtk(path)
        except SystemExit:
            raise
        except Exception as e:  # report which file and why, then fail
            raise SystemExit(f"{path}: {reader} failed: {type(e).__name__}: {e}")
        r["file"] = path
        r["reader"] = reader
        out.append(r)
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1:])
