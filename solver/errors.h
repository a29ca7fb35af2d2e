// Typed errors thrown by the libraries. Only app/ turns them into messages and exit statuses.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace sph {

// The state went bad during a step: a non-finite value, or a particle outside the domain.
class UnstableError : public std::runtime_error {
 public:
  UnstableError(const std::string& what, int64_t step_, double time_, int32_t particle_id_)
      : std::runtime_error(what), step(step_), time(time_), particle_id(particle_id_) {}
  int64_t step;         // 1-based index of the step that produced the bad state
  double time;          // simulated time at the end of that step, s
  int32_t particle_id;  // the lowest id of a particle affected
};

}  // namespace sph
