// Compiled as C++17 (see CMakeLists.txt): VTK 9.1's vtkSMPTools.h declares constructors with
// template arguments (vtkSMPTools_FunctorInternal<F, false>(...)), which C++20 rejects.
#include "surface/vtk_threads.h"

#include <vtkSMPTools.h>

namespace sph {

void set_vtk_threads(int threads) {
  vtkSMPTools::Initialize(threads > 0 ? threads : 1);
}

}  // namespace sph
