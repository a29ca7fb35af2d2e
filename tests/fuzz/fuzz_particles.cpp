// Fuzzes the particle-series reader: the same bytes read as a .vtp and as a .vtu file. The
// reader must return particles or throw IoError: a crash, a sanitizer report, any other
// exception or a hang is a bug. What it returns must be consistent (every array as long as the
// points) and must survive being written and read back.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_input.h"
#include "io/vtk_io.h"

namespace {

bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b));
}

void check(const sph::Particles& p, const std::string& what) {
  const std::size_t n = p.size();
  if (p.velocity.size() != n || p.density.size() != n || p.pressure.size() != n || p.id.size() != n)
    sph::fuzz::fail(what + ": arrays of different lengths");
}

void read_as(const char* name, const uint8_t* data, std::size_t size) {
  const auto file = sph::fuzz::write_scratch(name, data, size);
  sph::Particles p;
  try {
    p = sph::io::read_particles(file);
  } catch (const sph::io::IoError&) {
    return;
  }
  check(p, name);
  // What was read writes and reads back: same points, same bits.
  const bool vtu = std::strstr(name, ".vtu") != nullptr;
  const auto back = sph::fuzz::scratch_dir() / (vtu ? "back.vtu" : "back.vtp");
  sph::io::write_particles(p, back,
                           vtu ? sph::io::ParticleFormat::Vtu : sph::io::ParticleFormat::Vtp, true);
  const sph::Particles q = sph::io::read_particles(back);
  check(q, "read back");
  if (q.size() != p.size()) sph::fuzz::fail("read back a different number of points");
  // The writer puts particles in id order: point i of the copy is point order[i] of the input.
  const std::vector<uint32_t> order = sph::io::id_order(p);
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int a = 0; a < 3; ++a)
      if (!same_bits(p.position[order[i]][a], q.position[i][a]))
        sph::fuzz::fail("point " + std::to_string(order[i]) + " changed on the way back");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  // Every encoding VTK reads: ASCII, raw appended (what sph writes), base64 appended and inline
  // "binary" arrays, compressed or not (check_claims in io/vtk_io.cpp decodes base64 headers).
  read_as("input.vtp", data, size);
  read_as("input.vtu", data, size);
  return 0;
}
