// Private to solver/: wall-clock intervals for PhaseTimes and ModelStats (io/clock.h is io's).
#pragma once

#include <chrono>

namespace sph {

using SteadyClock = std::chrono::steady_clock;
inline double seconds_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

}  // namespace sph
