// The speed/accuracy trade of a case: `sph bench tradeoff` runs it once per combination of
// --vary settings and measures each run; `sph sweep` writes one resolved case file per
// combination instead, for a scheduler to start.
//
// --vary KEY=V1,V2,...     V are JSON values (a bare word is a string, as for --set), separated
//                          by the commas outside brackets and quotes: time.dt=6e-5,3e-5 or
//                          gravity=[0,-9.81,0],[0,-1.62,0].
// --vary K1,K2,...=[a1,a2,...],[b1,b2,...]   linked keys: each value is an array with one entry
//                          per key, and the keys change together. This is how a resolution is
//                          varied (particles.spacing,particles.support_radius,particles.radius,
//                          time.dt together keep h / spacing and the CFL number fixed) and how a
//                          set of models is switched as one (fluid.equation_of_state,
//                          time.integrator,walls.particles). Chosen over a pseudo-key such as
//                          "resolution": it works for every key of every case, and the table
//                          shows the values that ran rather than a factor the reader must expand.
// Combinations are the Cartesian product, the last --vary changing fastest; each is applied as
// --set overrides after the user's own --set.
//
// Per run (DIR/run_NNN/ holds its frames, case.json and log.txt, as sph run writes them):
// measured at sample times (every sample_interval of simulated time and at the end) from the
// solver's state in RunOptions::observe, so no frame is read back.
#pragma once

#include <atomic>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "io/case.h"

namespace sph::io {

// One --vary: its keys (one, or several linked) and its values, each a JSON text (for linked
// keys, an array with one entry per key).
struct VarySpec {
  std::vector<std::string> keys;
  std::vector<std::string> values;  // JSON
};

// Parses "KEY=V1,V2" or "K1,K2=[..],[..]". Throws CaseError naming the --vary, for: no '=', an
// empty key or value, unbalanced brackets or quotes, a value that is not JSON where it starts
// like JSON ('[', '{', '"'), a linked value that is not an array of one entry per key, a value
// listed twice.
VarySpec parse_vary(const std::string& text);

// One run's settings: per spec, the index of its value, and the --set overrides they make.
struct Combination {
  std::vector<std::size_t> choice;
  std::vector<std::string> overrides;  // "key=json"
  std::string label;                   // values only, for plots: "tait/leapfrog/true, 6e-05"
};

// The Cartesian product, the last spec fastest. Throws CaseError when a key appears in two specs.
std::vector<Combination> combinations(const std::vector<VarySpec>& specs);

// Loads the case of every combination (the user's --set first, then the combination's) before
// anything runs or is written: an unknown key or a bad value is a CaseError naming the --vary and
// the combination.
std::vector<Case> load_combinations(const std::filesystem::path& case_file,
                                    const std::vector<std::string>& sets,
                                    const std::vector<VarySpec>& specs,
                                    const std::vector<Combination>& combos);

// Indices of the points (x_i, y_i) no other point is at least as good as on both and better on
// one (both minimised), ascending by x. Points with a non-finite coordinate are left out.
std::vector<std::size_t> pareto_front(const std::vector<double>& x, const std::vector<double>& y);

struct TradeoffRow {
  std::string status = "ok";  // "ok", or "unstable" (message says why)
  std::string message;
  std::size_t particles = 0;  // at the end
  int64_t steps = 0;
  double simulated = 0;           // s reached
  double wall_seconds = 0;        // run_case's whole wall time (frames, observation included)
  double solver_seconds = 0;      // the solver's phases only
  double wall_per_simulated = 0;  // s per s of simulated time
  double solver_per_simulated = 0;
  double memory_mib = 0;    // max over samples of Simulation::memory_bytes(), MiB
  double peak_rss_mib = 0;  // the process's peak resident set during this run, MiB (see .cpp)
  // Over the samples (t > 0) and the "bulk" particles: those with at least 80% of a full
  // lattice neighbourhood (fluid and boundary particles closer than h): free-surface and spray
  // particles lack neighbours, so their low density is the kernel's truncation, not compression.
  double density_error_mean = 0;  // mean over samples of the mean of |rho - rho0| / rho0
  double density_error_max = 0;   // max over samples and bulk particles of |rho - rho0| / rho0
  double volume_drift = 0;        // sum m / rho over all particles at the end / at t = 0, - 1
  double energy_drift = 0;        // (E_end - E_0) / U_0, E = kinetic + potential, U_0 the initial
                                  // potential above the domain's lowest corner; NaN: no gravity or
                                  // emitters (the mass changes)
  double front_rms = 0;           // Martin & Moyce's surge front Z, RMS over 0 < T <= 3; NaN: not
                                  // that case, or the run ended before the points
  double height_rms = 0;          // their residual height H, RMS over 0 < tau <= 3; NaN likewise
  double surface_volume_error = 0;  // (V_surface - N m / rho0) / (N m / rho0) at the end; NaN:
                                    // the case has no surface, or the mesh is not closed
  bool pareto = false;
};

struct TradeoffSettings {
  std::filesystem::path case_file;
  std::vector<std::string> sets;
  std::vector<VarySpec> specs;
  std::filesystem::path out;
  int threads = 1;
  double sample_interval = 0;  // s; 0: time.end / 200
  std::ostream* console = nullptr;
  const std::atomic<bool>* stop = nullptr;  // as RunOptions::stop
  std::string version;
};

struct TradeoffResult {
  std::vector<Combination> combos;
  std::vector<TradeoffRow> rows;
  // The error on the plot's y axis and of the Pareto front: "front_rms" when every run that
  // finished has one, else "density_error_max".
  std::string error_name;
  bool plotted = false;
  std::string plot_message;
};

// Validates every combination (CaseError, nothing written), then runs each into
// out/run_NNN (NNN from 000), writing out/tradeoff.csv after each run (so an interrupted bench
// keeps the rows it finished), then out/plot_tradeoff.py and out/tradeoff.png (a failed plot is
// reported in the result). An unstable run is a row, not an error. Throws Interrupted, IoError.
TradeoffResult run_tradeoff(const TradeoffSettings& settings);

// The CSV: run,label,<one column per --vary, headed by its keys>,status,message,particles,steps,
// simulated_s,wall_s,solver_s,wall_per_sim_s,solver_per_sim_s,memory_mib,peak_rss_mib,
// density_error_mean,density_error_max,volume_drift,energy_drift,front_rms,height_rms,
// surface_volume_error,pareto. Empty fields for NaN.
std::string tradeoff_csv(const std::vector<VarySpec>& specs, const std::vector<Combination>& combos,
                         const std::vector<TradeoffRow>& rows);

// `sph sweep`: out/run_NNN.json (resolved cases, loadable by sph run) and out/sweep.csv
// (file,<one column per --vary>). Validates every combination first (CaseError, nothing
// written). Returns the files written, in combination order.
std::vector<std::filesystem::path> write_sweep(const std::filesystem::path& case_file,
                                               const std::vector<std::string>& sets,
                                               const std::vector<VarySpec>& specs,
                                               const std::filesystem::path& out,
                                               const std::string& version = "");

}  // namespace sph::io
