// Private to io/: wall-clock intervals for the timings the runs log.
#pragma once

#include <chrono>

namespace sph::io {

using Clock = std::chrono::steady_clock;
inline double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace sph::io
