// Result quoting and private mounts for the end-to-end tests that need a small disk or a
// read-only folder; running commands is cli_run.h's run().
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli_run.h"  // run() and slurp()

namespace sph::test {

inline std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs a shell script in a private mount namespace, so the mounts it makes (a small tmpfs, a
// read-only bind) are seen by it alone and vanish when it ends. As root, `unshare -m`; otherwise
// `unshare -rm`, which needs unprivileged user namespaces.
inline Result in_private_mounts(const std::string& script) {
  const std::string unshare = geteuid() == 0 ? "unshare -m" : "unshare -rm";
  return run(unshare + " sh -c " + quoted("set -e; " + script));
}

// Why private mounts cannot be used here, or "" when they can (a tmpfs mounts in a scratch dir).
inline std::string private_mounts_unavailable(const std::filesystem::path& scratch) {
  std::filesystem::create_directories(scratch);
  const Result probe =
      in_private_mounts("mount -t tmpfs -o size=64k tmpfs " + quoted(scratch.string()) +
                        "; touch " + quoted((scratch / "probe").string()));
  if (probe.status == 0) return "";
  return "cannot mount a tmpfs in a private mount namespace here (" +
         std::string(geteuid() == 0 ? "unshare -m" : "unshare -rm") + " failed: " + probe.out +
         "); this test needs root or unprivileged user namespaces";
}

}  // namespace sph::test
