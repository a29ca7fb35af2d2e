// Running sph (and shell scripts around it) from the end-to-end tests, and private mounts for
// the tests that need a small disk or a read-only folder.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace sph::test {

struct Shell {
  int status = -1;  // the exit status; -1 when killed by a signal
  std::string out;  // stdout and stderr together
};

inline Shell shell(const std::string& command) {
  Shell r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline std::string slurp_file(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs a shell script in a private mount namespace, so the mounts it makes (a small tmpfs, a
// read-only bind) are seen by it alone and vanish when it ends. As root, `unshare -m`; otherwise
// `unshare -rm`, which needs unprivileged user namespaces.
inline Shell in_private_mounts(const std::string& script) {
  const std::string unshare = geteuid() == 0 ? "unshare -m" : "unshare -rm";
  return shell(unshare + " sh -c " + quoted("set -e; " + script));
}

// Why private mounts cannot be used here, or "" when they can (a tmpfs mounts in a scratch dir).
inline std::string private_mounts_unavailable(const std::filesystem::path& scratch) {
  std::filesystem::create_directories(scratch);
  const Shell probe =
      in_private_mounts("mount -t tmpfs -o size=64k tmpfs " + quoted(scratch.string()) +
                        "; touch " + quoted((scratch / "probe").string()));
  if (probe.status == 0) return "";
  return "cannot mount a tmpfs in a private mount namespace here (" +
         std::string(geteuid() == 0 ? "unshare -m" : "unshare -rm") + " failed: " + probe.out +
         "); this test needs root or unprivileged user namespaces";
}

}  // namespace sph::test
