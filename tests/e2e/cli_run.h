// Running the sph executable from the end-to-end tests: its status and everything it printed.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace sph::test {

inline const std::string kSph = SPH_BINARY;
inline const std::filesystem::path kSource = SPH_SOURCE_DIR;

struct Result {
  int status = -1;  // the exit status; -1 when the shell did not exit normally
  std::string out;  // stdout and stderr together
};

// Runs a shell command line.
inline Result run(const std::string& args) {
  Result r;
  const std::string cmd = args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace sph::test
