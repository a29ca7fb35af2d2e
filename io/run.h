// Running a case into an output folder: the loop that steps the solver and writes a frame at
// every frame_interval of simulated time, the same code for the command line, tests and benches.
//
// OUT/case.json        the resolved case, with provenance
// OUT/particles.pvd    one DataSet per frame, timestep = simulated seconds
// OUT/particles/NNNNNN.vtp (or .vtu)
// OUT/surface.pvd, OUT/surface/NNNNNN.vtp   when the case has a "surface" block
// OUT/log.txt          what the run printed, with timings
// Frames land exactly on multiples of time.frame_interval: the step before a frame is shortened
// to reach it. Every file is written whole (temporary name, then rename), and the .pvd is
// rewritten after each frame, so a run that stops, for whatever reason, leaves a readable series.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <stdexcept>
#include <string>

#include "io/case.h"
#include "solver/simulation.h"

namespace sph::io {

struct RunOptions {
  std::filesystem::path out;        // output folder; created if missing
  int threads = 1;                  // OpenMP threads
  bool progress = false;            // a live progress line (for terminals); never logged
  std::ostream* console = nullptr;  // where messages go besides OUT/log.txt; nullptr: nowhere
  std::string version = "";         // program version for case.json's provenance
  // Polled between steps: when it becomes true the run stops after the frame it is on (or
  // before the next step) with every written frame listed, and run_case throws Interrupted.
  const std::atomic<bool>* stop = nullptr;
  // Called with the solver after the initial evaluation (t = 0) and after every step, to measure
  // the flow more often than frames are written (sph validate). Must not change the simulation.
  std::function<void(const Simulation&)> observe;
};

// The run was asked to stop (RunOptions::stop); the frames written so far are complete.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunReport {
  int64_t steps = 0;
  std::size_t frames = 0;
  std::size_t particles = 0;
  double simulated = 0;  // s
  double wall_seconds = 0;
  double output_seconds = 0;   // writing particle frames
  double surface_seconds = 0;  // reconstructing and writing surface frames
  std::size_t surface_triangles = 0;
  PhaseTimes phases;
};

// Throws UnstableError (after the frames before it are safely written and listed), IoError.
RunReport run_case(const Case& c, const RunOptions& options);

// Frame times of a case: 0, dt_f, 2 dt_f, ... up to time.end (and time.end itself if it is not a
// multiple). Exposed so tests can check a .pvd against it.
std::vector<double> frame_times(const TimeDef& time);

}  // namespace sph::io
