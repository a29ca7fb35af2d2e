// Thread count of VTK's SMP back-end (TBB in Debian's VTK), used by vtkFlyingEdges3D and the
// other threaded VTK filters. Process-wide: VTK keeps one setting.
#pragma once

namespace sph {

void set_vtk_threads(int threads);

}  // namespace sph
