# ParaView reads the Gauss-point fields of a multiscale run (gauss.pvd: one vertex per REV,
# pieces from every rank) and its mesh fields (mesh.pvd). Run by pvpython (ctest
# io.paraview_reads_gauss_points, only where ParaView is installed).
import math
import sys

from paraview import servermanager
from paraview.simple import PVDReader

run, points = sys.argv[1], int(sys.argv[2])
failed = False
for name, kind, fields in (("gauss.pvd", "point", ("W2_macro", "W2_meso_grain", "kinetic",
                                                    "loops_L3", "sigma_yy")),
                           ("mesh.pvd", "mesh", ("W2", "sigma_yy", "displacement"))):
    r = PVDReader(FileName=run + "/" + name)
    times = r.TimestepValues
    last = times[-1] if hasattr(times, "__len__") else times
    r.UpdatePipeline(time=last)
    data = servermanager.Fetch(r)
    arrays = data.GetPointData()  # deal.II writes its cell fields as point data too
    missing = [f for f in fields if arrays.GetArray(f) is None]
    finite = all(math.isfinite(arrays.GetArray(f).GetRange()[0]) for f in fields if f not in missing)
    n = data.GetNumberOfPoints()
    ok = not missing and finite and (kind != "point" or n == points)
    print(f"{name}: {n} points, {data.GetNumberOfCells()} cells, missing {missing}, finite {finite}")
    failed |= not ok
sys.exit(1 if failed else 0)
