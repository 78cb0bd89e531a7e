# ParaView reads the XDMF files of a run with the meso-analysis: the grains of snapshots.xdmf,
# the loop polygons of meso_loops.xdmf with their fields, the map of meso_map.xdmf. Run by
# pvpython (ctest io.paraview_reads_xdmf, only where ParaView is installed).
import sys

from paraview.simple import Xdmf3ReaderS

run = sys.argv[1]
failed = False
for name, field in (("snapshots.xdmf", "kinetic_energy"), ("meso_loops.xdmf", "W2_grain_avg"),
                    ("meso_map.xdmf", "mean_deviatoric_strain")):
    r = Xdmf3ReaderS(FileName=[run + "/" + name])
    times = r.TimestepValues
    first = times[0] if hasattr(times, "__len__") else times
    r.UpdatePipeline(time=first)
    info = r.GetDataInformation()
    names = [r.CellData.GetArray(i).GetName() for i in range(r.CellData.GetNumberOfArrays())]
    names += [r.PointData.GetArray(i).GetName() for i in range(r.PointData.GetNumberOfArrays())]
    ok = info.GetNumberOfCells() > 0 and field in names
    print(f"{name}: {info.GetNumberOfCells()} cells, {info.GetNumberOfPoints()} points, "
          f"{len(names)} fields, {field}: {'yes' if field in names else 'missing'}")
    failed |= not ok
sys.exit(1 if failed else 0)
