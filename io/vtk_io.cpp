#include "io/vtk_io.h"

#include <unistd.h>
#include <vtkCellArray.h>
#include <vtkCellType.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPointSet.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <cctype>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "io/vtk_xml.h"

namespace sph::io {

namespace fs = std::filesystem;

fs::path temporary_for(const fs::path& file) {
  return file.parent_path() / ("." + file.filename().string() + ".tmp" + std::to_string(getpid()));
}

void commit_file(const fs::path& tmp, const fs::path& file) {
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw IoError(file.string() + ": cannot move the finished file into place: " + ec.message());
  }
}

std::string frame_file_name(std::size_t k, const std::string& ext) {
  std::ostringstream s;
  s << std::setw(6) << std::setfill('0') << k << "." << ext;
  return s.str();
}

namespace {}  // namespace

// Point k of the output is the particle with id k, when ids are 0..n-1 (they are unless a
// model adds or removes particles); otherwise the solver's order is kept.
std::vector<uint32_t> id_order(const Particles& p) {
  const std::size_t n = p.size();
  std::vector<uint32_t> order(n);
  std::vector<char> seen(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const int32_t id = p.id[k];
    if (id < 0 || std::size_t(id) >= n || seen[id]) {
      for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<uint32_t>(i);
      return order;
    }
    seen[id] = 1;
    order[id] = static_cast<uint32_t>(k);
  }
  return order;
}

void write_particles(const Particles& particles, const fs::path& file, ParticleFormat format,
                     bool compress) {
  const std::size_t n = particles.size();
  const std::vector<uint32_t> order = id_order(particles);

  vtkNew<vtkFloatArray> xyz;
  xyz->SetNumberOfComponents(3);
  xyz->SetNumberOfTuples(static_cast<vtkIdType>(n));
  float* px = xyz->GetPointer(0);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 x = particles.position[order[i]];
    px[3 * i] = x.x, px[3 * i + 1] = x.y, px[3 * i + 2] = x.z;
  }
  vtkNew<vtkPoints> points;
  points->SetData(xyz);

  // One vertex cell per point, so ParaView renders the particles in every representation.
  vtkNew<vtkIdTypeArray> offsets, connectivity;
  offsets->SetNumberOfTuples(static_cast<vtkIdType>(n + 1));
  connectivity->SetNumberOfTuples(static_cast<vtkIdType>(n));
  for (std::size_t i = 0; i <= n; ++i) offsets->SetValue(vtkIdType(i), vtkIdType(i));
  for (std::size_t i = 0; i < n; ++i) connectivity->SetValue(vtkIdType(i), vtkIdType(i));
  vtkNew<vtkCellArray> verts;
  verts->SetData(offsets, connectivity);

  vtkSmartPointer<vtkPointSet> data;
  if (format == ParticleFormat::Vtp) {
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->SetPoints(points);
    poly->SetVerts(verts);
    data = poly;
  } else {
    auto grid = vtkSmartPointer<vtkUnstructuredGrid>::New();
    grid->SetPoints(points);
    grid->SetCells(VTK_VERTEX, verts);
    data = grid;
  }

  for (const FieldView& f : particles.fields()) {
    vtkSmartPointer<vtkDataArray> arr;
    const std::size_t c = f.components;
    if (f.type == FieldView::Type::Float32) {
      auto a = vtkSmartPointer<vtkFloatArray>::New();
      a->SetNumberOfComponents(f.components);
      a->SetNumberOfTuples(static_cast<vtkIdType>(n));
      const float* src = static_cast<const float*>(f.data);
      float* dst = a->GetPointer(0);
      for (std::size_t i = 0; i < n; ++i) std::memcpy(dst + i * c, src + order[i] * c, c * 4);
      arr = a;
    } else {
      auto a = vtkSmartPointer<vtkIntArray>::New();
      a->SetNumberOfComponents(f.components);
      a->SetNumberOfTuples(static_cast<vtkIdType>(n));
      const int32_t* src = static_cast<const int32_t*>(f.data);
      int* dst = a->GetPointer(0);
      for (std::size_t i = 0; i < n; ++i) std::memcpy(dst + i * c, src + order[i] * c, c * 4);
      arr = a;
    }
    arr->SetName(f.name.c_str());
    data->GetPointData()->AddArray(arr);
  }
  if (data->GetPointData()->HasArray("velocity"))
    data->GetPointData()->SetActiveVectors("velocity");

  write_xml_atomic(data, file, compress, "particle file");
}

void write_xml_atomic(vtkPointSet* data, const fs::path& file, bool compress,
                      const std::string& what) {
  const fs::path tmp = temporary_for(file);
  auto configure = [&](auto* w) {
    w->SetFileName(tmp.c_str());
    w->SetInputData(data);
    w->SetDataModeToAppended();
    w->EncodeAppendedDataOff();  // raw binary, not base64
    w->SetIdTypeToInt32();
    w->SetHeaderTypeToUInt64();  // blocks over 4 GiB stay readable
    if (compress)
      w->SetCompressorTypeToZLib();
    else
      w->SetCompressorTypeToNone();
    return w->Write() == 1 && w->GetErrorCode() == vtkErrorCode::NoError;
  };
  bool ok;
  if (data->IsA("vtkPolyData")) {
    vtkNew<vtkXMLPolyDataWriter> w;
    ok = configure(w.Get());
  } else {
    vtkNew<vtkXMLUnstructuredGridWriter> w;
    ok = configure(w.Get());
  }
  if (!ok) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw IoError(file.string() + ": VTK could not write the " + what +
                  " (disk full or folder not writable?)");
  }
  commit_file(tmp, file);
}

namespace {
// VTK's XML readers report a truncated or garbled file through their error events, not always
// through GetErrorCode(): listen for them (this also keeps VTK from printing to stderr).
class ErrorFlag : public vtkCommand {
 public:
  static ErrorFlag* New() { return new ErrorFlag; }
  void Execute(vtkObject*, unsigned long, void* data) override {
    if (!failed && data) message = static_cast<const char*>(data);
    failed = true;
  }
  bool failed = false;
  std::string message;
};

// A VTK XML file ends with its closing tag; one cut short anywhere (even inside the XML header,
// where VTK's readers quietly return an empty data set) does not.
bool ends_with_closing_tag(const fs::path& file) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  const std::streamoff size = in.tellg();
  const std::streamoff tail = std::min<std::streamoff>(size, 64);
  std::string end(static_cast<std::size_t>(tail), '\0');
  in.seekg(size - tail);
  in.read(end.data(), tail);
  while (!end.empty() && std::isspace(static_cast<unsigned char>(end.back()))) end.pop_back();
  return end.size() >= 10 && end.compare(end.size() - 10, 10, "</VTKFile>") == 0;
}

template <class Reader>
vtkSmartPointer<vtkPointSet> read_xml(const fs::path& file, const char* kind) {
  vtkNew<Reader> r;
  if (!r->CanReadFile(file.c_str()))
    throw IoError(file.string() + ": not a VTK XML " + kind + " file");
  if (!ends_with_closing_tag(file))
    throw IoError(file.string() + ": the " + kind + " file is truncated (no closing </VTKFile>)");
  vtkNew<ErrorFlag> errors;
  r->AddObserver(vtkCommand::ErrorEvent, errors);
  r->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errors);
  r->SetFileName(file.c_str());
  r->Update();
  vtkPointSet* out = r->GetOutput();
  const bool short_read = out && out->GetNumberOfPoints() != r->GetNumberOfPoints();
  if (errors->failed || r->GetErrorCode() != vtkErrorCode::NoError || !out || short_read) {
    std::string why = errors->message;
    while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
    const std::size_t nl = why.rfind('\n');
    if (nl != std::string::npos) why = why.substr(nl + 1);
    throw IoError(file.string() + ": VTK could not read the " + kind + " file (truncated or " +
                  "corrupt?)" + (why.empty() ? "" : ": " + why));
  }
  return out;
}
}  // namespace

Particles read_particles(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw IoError(file.string() + ": no such particle file");
  vtkSmartPointer<vtkPointSet> data;
  const std::string ext = file.extension().string();
  if (ext == ".vtp")
    data = read_xml<vtkXMLPolyDataReader>(file, "PolyData");
  else if (ext == ".vtu")
    data = read_xml<vtkXMLUnstructuredGridReader>(file, "UnstructuredGrid");
  else
    throw IoError(file.string() + ": unknown particle file type '" + ext + "': allowed .vtp, .vtu");
  Particles p;
  const vtkIdType n = data->GetNumberOfPoints();
  for (vtkIdType i = 0; i < n; ++i) {
    double x[3];
    data->GetPoint(i, x);
    p.add({float(x[0]), float(x[1]), float(x[2])}, {});
  }
  vtkPointData* pd = data->GetPointData();
  for (int a = 0; a < pd->GetNumberOfArrays(); ++a) {
    vtkDataArray* arr = pd->GetArray(a);
    if (!arr || !arr->GetName() || arr->GetNumberOfTuples() != n) continue;
    const std::string name = arr->GetName();
    const int c = arr->GetNumberOfComponents();
    if (name == "velocity" && c == 3) {
      for (vtkIdType i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) p.velocity[i][k] = float(arr->GetComponent(i, k));
    } else if (name == "density" && c == 1) {
      for (vtkIdType i = 0; i < n; ++i) p.density[i] = float(arr->GetComponent(i, 0));
    } else if (name == "pressure" && c == 1) {
      for (vtkIdType i = 0; i < n; ++i) p.pressure[i] = float(arr->GetComponent(i, 0));
    } else if (name == "id" && c == 1) {
      for (vtkIdType i = 0; i < n; ++i) p.id[i] = static_cast<int32_t>(arr->GetComponent(i, 0));
    } else {
      std::vector<float>& f = p.add_field(name, c);
      for (vtkIdType i = 0; i < n; ++i)
        for (int k = 0; k < c; ++k) f[i * c + k] = float(arr->GetComponent(i, k));
    }
  }
  return p;
}

void write_file_atomic(const fs::path& file, const std::string& text) {
  const fs::path tmp = temporary_for(file);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw IoError(file.string() + ": cannot write (disk full or folder not writable?)");
    }
  }
  commit_file(tmp, file);
}

void PvdCollection::add(double time, const std::string& relative) {
  entries_.emplace_back(time, relative);
}

void PvdCollection::write() const {
  std::ostringstream s;
  s << "<?xml version=\"1.0\"?>\n"
    << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
    << "  <Collection>\n";
  for (const auto& [t, f] : entries_) {
    // Shortest text that reads back to the same double: 0.15, not 0.15000000000000002.
    char buf[64];
    const auto end = std::to_chars(buf, buf + sizeof buf, t).ptr;
    s << "    <DataSet timestep=\"" << std::string(buf, end) << "\" group=\"\" part=\"0\" file=\""
      << f << "\"/>\n";
  }
  s << "  </Collection>\n</VTKFile>\n";
  write_file_atomic(file_, s.str());
}

}  // namespace sph::io
