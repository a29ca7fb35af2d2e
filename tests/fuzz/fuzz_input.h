// Shared by the fuzz targets: a scratch file per process for the readers that take a path.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace sph::fuzz {

// A folder for this process's scratch files: under $SPH_FUZZ_SCRATCH, else in /dev/shm when
// there is one (no disk traffic at thousands of files per second), else the temp folder. A
// crash skips the clean-up at exit, hence the variable.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    const char* chosen = std::getenv("SPH_FUZZ_SCRATCH");  // scripts/fuzz sets it, removes it
    const std::filesystem::path base = chosen ? std::filesystem::path(chosen)
                                       : std::filesystem::is_directory("/dev/shm", ec)
                                           ? std::filesystem::path("/dev/shm")
                                           : std::filesystem::temp_directory_path();
    auto d = base / ("sph-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code e;
      std::filesystem::remove_all(scratch_dir(), e);
    });
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_scratch(const std::string& name, const uint8_t* data,
                                           std::size_t size) {
  const std::filesystem::path f = scratch_dir() / name;
  std::ofstream out(f, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz: cannot write the scratch file %s\n", f.c_str());
    std::abort();
  }
  return f;
}

// A broken property: report it as a crash, with what was seen.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz: property violated: %s\n", what.c_str());
  std::abort();
}

}  // namespace sph::fuzz
