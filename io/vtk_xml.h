// Private to io/: writing a VTK data set as a binary XML file, whole or not at all. (The public
// headers stay free of VTK types.)
#pragma once

#include <vtkPointSet.h>
#include <vtkSmartPointer.h>

#include <filesystem>
#include <string>

namespace sph::io {

// Writes data (vtkPolyData as .vtp, vtkUnstructuredGrid as .vtu) with binary appended arrays,
// 32-bit ids, 64-bit block headers and optional zlib, under a temporary name renamed into place.
// what names the content in the IoError thrown on failure ("particle file", "surface").
void write_xml_atomic(vtkPointSet* data, const std::filesystem::path& file, bool compress,
                      const std::string& what);

// Reads a .vtp or .vtu file with every check read_particles makes first (a regular file, the
// closing tag, header claims against the file's size: see check_claims in vtk_io.cpp) and VTK's
// errors caught. Throws BadFileError naming the file; what ("surface file") names its role.
vtkSmartPointer<vtkPointSet> read_xml_checked(const std::filesystem::path& file,
                                              const std::string& what);

}  // namespace sph::io
