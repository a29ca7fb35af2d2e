// Particle files and .pvd collections (io/vtk_io.h): written files read back identically, in id
// order, by our reader and by VTK's own (what ParaView sees); failures leave nothing behind.
#include "io/vtk_io.h"

#include <gtest/gtest.h>
#include <vtkCellType.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkObject.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLDataElement.h>
#include <vtkXMLDataParser.h>
#include <vtkXMLPolyDataReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "pvd_oracle.h"
#include "temp_dir.h"

namespace sph::io {
namespace {

namespace fs = std::filesystem;
using test::entries;
using test::parse_pvd;
using test::PvdEntry;
using test::TempDir;

// Silences VTK's error output (a failing writer or reader prints to stderr) for one scope.
class QuietVtk {
 public:
  QuietVtk() : was_(vtkObject::GetGlobalWarningDisplay()) { vtkObject::GlobalWarningDisplayOff(); }
  ~QuietVtk() { vtkObject::SetGlobalWarningDisplay(was_); }

 private:
  int was_;
};

// n particles with random state, a 3-component and a 1-component extra field, and then shuffled,
// so that storage order differs from id order.
Particles random_particles(std::size_t n, uint32_t seed) {
  Particles p;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  for (std::size_t i = 0; i < n; ++i) p.add({u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)});
  for (std::size_t i = 0; i < n; ++i) {
    p.density[i] = 1000.0f + u(rng);
    p.pressure[i] = 100.0f * u(rng);
  }
  std::vector<float>& vorticity = p.add_field("vorticity", 3);
  for (float& x : vorticity) x = u(rng);
  std::vector<float>& temperature = p.add_field("temperature", 1);
  for (float& x : temperature) x = 300.0f + u(rng);
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::shuffle(order.begin(), order.end(), rng);
  p.permute(order);
  return p;
}

// Index (in storage order) of the particle with each id.
std::vector<std::size_t> by_id(const Particles& p) {
  std::vector<std::size_t> k(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) k[p.id[i]] = i;
  return k;
}

// The data of a registered field, found through fields() as a writer would.
const float* field(const Particles& p, const std::string& name, int components) {
  for (const FieldView& f : p.fields())
    if (f.name == name) {
      EXPECT_EQ(f.components, components) << name;
      EXPECT_EQ(f.type, FieldView::Type::Float32) << name;
      return static_cast<const float*>(f.data);
    }
  ADD_FAILURE() << "no field " << name;
  return nullptr;
}

// The particles read back are the ones written, in id order, every value bit for bit.
void expect_same_in_id_order(const Particles& written, Particles& read) {
  ASSERT_EQ(read.size(), written.size());
  const float* wv = field(written, "vorticity", 3);
  const float* wt = field(written, "temperature", 1);
  ASSERT_TRUE(wv && wt);
  const std::vector<float>& rv = read.add_field("vorticity", 3);
  const std::vector<float>& rt = read.add_field("temperature", 1);
  ASSERT_EQ(rv.size(), 3 * written.size());
  ASSERT_EQ(rt.size(), written.size());
  const std::vector<std::size_t> at = by_id(written);
  for (std::size_t k = 0; k < read.size(); ++k) {
    const std::size_t i = at[k];
    ASSERT_EQ(read.id[k], int32_t(k)) << "point " << k << " must be the particle with id " << k;
    EXPECT_EQ(read.position[k], written.position[i]) << k;
    EXPECT_EQ(read.velocity[k], written.velocity[i]) << k;
    EXPECT_EQ(read.density[k], written.density[i]) << k;
    EXPECT_EQ(read.pressure[k], written.pressure[i]) << k;
    for (int c = 0; c < 3; ++c) EXPECT_EQ(rv[3 * k + c], wv[3 * i + c]) << k;
    EXPECT_EQ(rt[k], wt[i]) << k;
  }
  // The reader registered the extras under their names, with their components, after the
  // built-in fields.
  const auto fields = read.fields();
  std::map<std::string, int> components;
  for (const FieldView& f : fields) components[f.name] = f.components;
  EXPECT_EQ(components.size(), 6u);
  EXPECT_EQ(components["vorticity"], 3);
  EXPECT_EQ(components["temperature"], 1);
  EXPECT_EQ(components.count("position"), 0u);
}

struct Variant {
  ParticleFormat format;
  const char* ext;
  bool compress;
};
constexpr Variant kVariants[] = {{ParticleFormat::Vtp, "vtp", true},
                                 {ParticleFormat::Vtp, "vtp", false},
                                 {ParticleFormat::Vtu, "vtu", true},
                                 {ParticleFormat::Vtu, "vtu", false}};

std::string name_of(const Variant& v) {
  return std::string(v.ext) + (v.compress ? " compressed" : " raw");
}

TEST(VtkIo, WriteThenReadGivesIdenticalParticlesInIdOrder) {
  TempDir dir("vtkio");
  const Particles p = random_particles(500, 1);
  // The shuffle really moved them.
  ASSERT_NE(p.id[0], 0);
  for (const Variant& v : kVariants) {
    SCOPED_TRACE(name_of(v));
    const fs::path file = dir / (std::string("frame.") + v.ext);
    write_particles(p, file, v.format, v.compress);
    ASSERT_TRUE(fs::is_regular_file(file));
    // Only the finished file is in the folder: no temporary left beside it.
    EXPECT_EQ(entries(dir.path()), std::set<std::string>{file.filename().string()});
    Particles back = read_particles(file);
    expect_same_in_id_order(p, back);
    fs::remove(file);
  }
}

TEST(VtkIo, CompressionMakesSmallerFilesOfTheSameData) {
  TempDir dir("vtkio");
  // Smooth data compresses: a lattice with constant velocity.
  Particles p;
  for (int i = 0; i < 4000; ++i)
    p.add({float(i % 20), float((i / 20) % 20), float(i / 400)}, {1.0f, 0.0f, 0.0f});
  write_particles(p, dir / "c.vtp", ParticleFormat::Vtp, true);
  write_particles(p, dir / "r.vtp", ParticleFormat::Vtp, false);
  EXPECT_LT(fs::file_size(dir / "c.vtp"), fs::file_size(dir / "r.vtp") / 2);
}

TEST(VtkIo, OverwritingReplacesTheFileWhole) {
  TempDir dir("vtkio");
  const fs::path file = dir / "f.vtp";
  write_particles(random_particles(300, 2), file, ParticleFormat::Vtp, true);
  const Particles second = random_particles(100, 3);
  write_particles(second, file, ParticleFormat::Vtp, true);
  Particles back = read_particles(file);
  expect_same_in_id_order(second, back);
  EXPECT_EQ(entries(dir.path()), std::set<std::string>{"f.vtp"});
}

TEST(VtkIo, NoParticles) {
  TempDir dir("vtkio");
  Particles empty;
  for (const Variant& v : kVariants) {
    SCOPED_TRACE(name_of(v));
    const fs::path file = dir / (std::string("empty.") + v.ext);
    write_particles(empty, file, v.format, v.compress);
    EXPECT_EQ(read_particles(file).size(), 0u);
  }
}

// What ParaView sees: VTK's own readers, the array names, types and components.
TEST(VtkIo, VtkReadersSeeTheArraysParaViewShows) {
  TempDir dir("vtkio");
  const Particles p = random_particles(200, 4);
  const std::map<std::string, int> expected = {{"velocity", 3},  {"density", 1},
                                               {"pressure", 1},  {"id", 1},
                                               {"vorticity", 3}, {"temperature", 1}};
  for (const Variant& v : kVariants) {
    SCOPED_TRACE(name_of(v));
    const fs::path file = dir / (std::string("frame.") + v.ext);
    write_particles(p, file, v.format, v.compress);
    vtkPointSet* data = nullptr;
    vtkNew<vtkXMLPolyDataReader> poly_reader;
    vtkNew<vtkXMLUnstructuredGridReader> grid_reader;
    if (v.format == ParticleFormat::Vtp) {
      ASSERT_TRUE(poly_reader->CanReadFile(file.c_str()));
      poly_reader->SetFileName(file.c_str());
      poly_reader->Update();
      vtkPolyData* poly = poly_reader->GetOutput();
      // One vertex cell per particle, so every representation draws them.
      EXPECT_EQ(poly->GetNumberOfVerts(), 200);
      EXPECT_EQ(poly->GetNumberOfCells(), 200);
      data = poly;
    } else {
      ASSERT_TRUE(grid_reader->CanReadFile(file.c_str()));
      grid_reader->SetFileName(file.c_str());
      grid_reader->Update();
      vtkUnstructuredGrid* grid = grid_reader->GetOutput();
      ASSERT_EQ(grid->GetNumberOfCells(), 200);
      for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c)
        ASSERT_EQ(grid->GetCellType(c), VTK_VERTEX) << "cell " << c;
      data = grid;
    }
    ASSERT_EQ(data->GetNumberOfPoints(), 200);
    EXPECT_EQ(data->GetPoints()->GetDataType(), VTK_FLOAT);
    vtkPointData* pd = data->GetPointData();
    std::map<std::string, int> seen;
    for (int a = 0; a < pd->GetNumberOfArrays(); ++a) {
      vtkDataArray* arr = pd->GetArray(a);
      ASSERT_NE(arr, nullptr);
      ASSERT_NE(arr->GetName(), nullptr);
      seen[arr->GetName()] = arr->GetNumberOfComponents();
      EXPECT_EQ(arr->GetNumberOfTuples(), 200) << arr->GetName();
      EXPECT_EQ(arr->GetDataType(), std::string(arr->GetName()) == "id" ? VTK_INT : VTK_FLOAT)
          << arr->GetName();
    }
    EXPECT_EQ(seen, expected);
    // velocity is the active vector array (glyphs pick it up without configuration).
    ASSERT_NE(pd->GetVectors(), nullptr);
    EXPECT_STREQ(pd->GetVectors()->GetName(), "velocity");
    // Point k is the particle with id k, and its position is that particle's.
    vtkDataArray* ids = pd->GetArray("id");
    const std::vector<std::size_t> at = by_id(p);
    for (vtkIdType k = 0; k < 200; ++k) {
      ASSERT_EQ(ids->GetComponent(k, 0), double(k));
      double x[3];
      data->GetPoint(k, x);
      EXPECT_EQ(float(x[0]), p.position[at[k]].x);
      EXPECT_EQ(float(x[2]), p.position[at[k]].z);
      EXPECT_EQ(float(pd->GetArray("velocity")->GetComponent(k, 1)), p.velocity[at[k]].y);
    }
  }
}

TEST(VtkIo, WritingIntoAMissingFolderThrowsAndLeavesNothing) {
  TempDir dir("vtkio");
  QuietVtk quiet;
  const Particles p = random_particles(50, 5);
  for (const Variant& v : kVariants) {
    SCOPED_TRACE(name_of(v));
    const fs::path file = dir / "missing" / (std::string("frame.") + v.ext);
    EXPECT_THROW(write_particles(p, file, v.format, v.compress), IoError);
    EXPECT_FALSE(fs::exists(dir / "missing"));
    EXPECT_TRUE(entries(dir.path()).empty());
  }
  EXPECT_THROW(write_file_atomic(dir / "missing" / "case.json", "{}"), IoError);
  EXPECT_TRUE(entries(dir.path()).empty());
}

// A file cut short, as a killed writer without the rename would leave it.
TEST(VtkIo, ReadingATruncatedFileThrows) {
  TempDir dir("vtkio");
  QuietVtk quiet;
  const Particles p = random_particles(400, 6);
  for (const Variant& v : kVariants) {
    const fs::path file = dir / (std::string("whole.") + v.ext);
    write_particles(p, file, v.format, v.compress);
    const std::string bytes = test::read_bytes(file);
    ASSERT_GT(bytes.size(), 1000u);
    for (double fraction : {0.1, 0.5, 0.9}) {
      SCOPED_TRACE(name_of(v) + " cut at " + std::to_string(fraction));
      const fs::path cut = dir / (std::string("cut.") + v.ext);
      test::write_bytes(cut, bytes.substr(0, std::size_t(double(bytes.size()) * fraction)));
      try {
        const Particles r = read_particles(cut);
        ADD_FAILURE() << "read_particles returned " << r.size() << " of " << p.size()
                      << " particles from a truncated file instead of throwing IoError";
      } catch (const IoError&) {
      }
    }
  }
}

TEST(VtkIo, ReadingSomethingElseThrows) {
  TempDir dir("vtkio");
  QuietVtk quiet;
  test::write_bytes(dir / "text.vtp", "hello, this is not a VTK file\n");
  EXPECT_THROW(read_particles(dir / "text.vtp"), IoError);
  test::write_bytes(dir / "text.vtu", "<?xml version=\"1.0\"?>\n<note>not VTK</note>\n");
  EXPECT_THROW(read_particles(dir / "text.vtu"), IoError);
  // A PolyData file under an UnstructuredGrid name.
  write_particles(random_particles(10, 7), dir / "poly.vtp", ParticleFormat::Vtp, true);
  fs::copy_file(dir / "poly.vtp", dir / "poly.vtu");
  EXPECT_THROW(read_particles(dir / "poly.vtu"), IoError);
  // Unknown extension, missing file, a folder.
  fs::copy_file(dir / "poly.vtp", dir / "poly.csv");
  EXPECT_THROW(read_particles(dir / "poly.csv"), IoError);
  EXPECT_THROW(read_particles(dir / "absent.vtp"), IoError);
  fs::create_directory(dir / "folder.vtp");
  EXPECT_THROW(read_particles(dir / "folder.vtp"), IoError);
}

TEST(VtkIo, WriteFileAtomic) {
  TempDir dir("vtkio");
  write_file_atomic(dir / "a.txt", "first");
  write_file_atomic(dir / "a.txt", "second, longer");
  EXPECT_EQ(test::read_bytes(dir / "a.txt"), "second, longer");
  EXPECT_EQ(entries(dir.path()), std::set<std::string>{"a.txt"});
}

// ---- .pvd collections -------------------------------------------------------------------------

TEST(Pvd, ListsEveryFrameAtItsTimeAfterEachWrite) {
  TempDir dir("pvd");
  PvdCollection pvd(dir / "particles.pvd");
  EXPECT_EQ(pvd.file(), dir / "particles.pvd");
  const std::vector<double> times = {0.0,      0.05, 0.1,       0.15,     0.1 + 0.2,
                                     3 * 0.05, 1e-7, 12345.678, 1.0 / 3.0};
  for (std::size_t k = 0; k < times.size(); ++k) {
    pvd.add(times[k], "particles/" + std::to_string(k) + ".vtp");
    EXPECT_EQ(pvd.size(), k + 1);
    pvd.write();
    const std::vector<PvdEntry> listed = parse_pvd(dir / "particles.pvd");
    ASSERT_EQ(listed.size(), k + 1);
    for (std::size_t i = 0; i <= k; ++i) {
      EXPECT_EQ(listed[i].time, times[i]) << "entry " << i << " must read back exactly";
      EXPECT_EQ(listed[i].file, "particles/" + std::to_string(i) + ".vtp");
    }
    EXPECT_EQ(entries(dir.path()), std::set<std::string>{"particles.pvd"});
  }
  // Shortest text that reads back to the same double.
  const std::string text = test::read_bytes(dir / "particles.pvd");
  EXPECT_NE(text.find("timestep=\"0.15\""), std::string::npos) << text;
  EXPECT_NE(text.find("timestep=\"0.05\""), std::string::npos) << text;
  EXPECT_NE(text.find("timestep=\"0\""), std::string::npos) << text;
  EXPECT_EQ(text.find("0.0500000000"), std::string::npos) << text;
  // 3 * 0.05 is not the double 0.15: it needs all 17 digits to read back as itself.
  EXPECT_NE(text.find("timestep=\"0.15000000000000002\""), std::string::npos) << text;
}

TEST(Pvd, WriteWithoutFramesIsAValidEmptyCollection) {
  TempDir dir("pvd");
  PvdCollection pvd(dir / "empty.pvd");
  pvd.write();
  EXPECT_TRUE(parse_pvd(dir / "empty.pvd").empty());
}

TEST(Pvd, WriteIntoAMissingFolderThrows) {
  TempDir dir("pvd");
  PvdCollection pvd(dir / "missing" / "particles.pvd");
  pvd.add(0.0, "particles/000000.vtp");
  EXPECT_THROW(pvd.write(), IoError);
  EXPECT_TRUE(entries(dir.path()).empty());
}

}  // namespace
}  // namespace sph::io
