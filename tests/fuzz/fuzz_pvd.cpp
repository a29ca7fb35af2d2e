// Fuzzes the .pvd reader on arbitrary text: it returns the DataSets or throws IoError, and
// what it returns is usable (a finite time and a file name for every entry).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.h"
#include "io/surface_run.h"
#include "io/vtk_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const auto file = sph::fuzz::write_scratch("input.pvd", data, size);
  try {
    for (const sph::io::PvdEntry& e : sph::io::read_pvd(file)) {
      if (!std::isfinite(e.time)) sph::fuzz::fail("an entry with time " + std::to_string(e.time));
      if (e.file.empty()) sph::fuzz::fail("an entry without a file");
    }
  } catch (const sph::io::IoError&) {
  }
  return 0;
}
