#include "io/run.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/clock.h"
#include "io/surface_run.h"
#include "io/vtk_io.h"
#include "solver/errors.h"

namespace sph::io {

namespace fs = std::filesystem;

namespace {

// Everything the run prints goes to the console (if any) and to OUT/log.txt.
class Log {
 public:
  Log(const fs::path& file, std::ostream* console)
      : file_(file, std::ios::trunc), console_(console) {
    if (!file_) throw IoError(file.string() + ": cannot write the log (folder not writable?)");
  }
  void line(const std::string& s) {
    if (console_) {
      if (progress_shown_) *console_ << "\r\033[K";
      *console_ << s << "\n" << std::flush;
      progress_shown_ = false;
    }
    file_ << s << "\n" << std::flush;
  }
  // For what app/ prints itself (errors go to stderr there, once).
  void file_only(const std::string& s) {
    if (console_ && progress_shown_) *console_ << "\r\033[K" << std::flush;
    progress_shown_ = false;
    file_ << s << "\n" << std::flush;
  }
  void progress(const std::string& s) {
    if (!console_) return;
    *console_ << "\r\033[K" << s << std::flush;
    progress_shown_ = true;
  }

 private:
  std::ofstream file_;
  std::ostream* console_;
  bool progress_shown_ = false;
};

std::string fixed(double x, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << x;
  return s.str();
}

std::string clock_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = std::lround(seconds);
  std::ostringstream o;
  o << std::setfill('0');
  if (s >= 3600)
    o << s / 3600 << ":" << std::setw(2) << (s / 60) % 60 << ":" << std::setw(2) << s % 60;
  else
    o << std::setw(2) << s / 60 << ":" << std::setw(2) << s % 60;
  return o.str();
}

std::string provenance(const std::string& version, const Case& c) {
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  nlohmann::json p = {
      {"program", "sph"}, {"version", version}, {"written", date}, {"source", c.source.string()}};
  return p.dump();
}

}  // namespace

// A ParaView script for the whole output: `paraview --script=OUT/view.py`. Also runs under
// pvpython, saving a picture of the last frame to $SPH_VIEW_SCREENSHOT when that is set.
std::string view_script(bool surface) {
  std::string s = R"PY(# Opens this sph output in ParaView: paraview --script=view.py
# (under pvpython, set SPH_VIEW_SCREENSHOT=file.png to save a picture of the last frame)
import os
from paraview.simple import *
here = os.path.dirname(os.path.abspath(__file__))
view = GetActiveViewOrCreate("RenderView")
particles = PVDReader(registrationName="particles", FileName=os.path.join(here, "particles.pvd"))
shown = Show(particles, view)
shown.SetRepresentationType("Points")
shown.PointSize = 2
ColorBy(shown, ("POINTS", "velocity", "Magnitude"))
lut = GetColorTransferFunction("velocity")
lut.ApplyPreset("Viridis (matplotlib)", True)
shown.SetScalarBarVisibility(view, True)
)PY";
  if (surface)
    s +=
        R"PY(surface = PVDReader(registrationName="surface", FileName=os.path.join(here, "surface.pvd"))
water = Show(surface, view)
water.SetRepresentationType("Surface")
water.ColorArrayName = [None, ""]
water.DiffuseColor = [0.25, 0.55, 0.95]
water.Opacity = 0.6
water.Specular = 0.4
)PY";
  s += R"PY(scene = GetAnimationScene()
scene.UpdateAnimationUsingDataTimeSteps()
scene.GoToLast()
shown.RescaleTransferFunctionToDataRange(False, True)
view.CameraPosition = [0, 0, 1]
view.CameraViewUp = [0, 1, 0]
ResetCamera(view)
Render(view)
shot = os.environ.get("SPH_VIEW_SCREENSHOT")
if shot:
    view.ViewSize = [1200, 700]
    SaveScreenshot(shot, view)
    os._exit(0)
)PY";
  return s;
}

std::vector<double> frame_times(const TimeDef& time) {
  std::vector<double> t;
  const double n = std::floor(time.end / time.frame_interval + 1e-9);
  for (long k = 0; k <= static_cast<long>(n); ++k) t.push_back(double(k) * time.frame_interval);
  if (time.end > t.back() + 1e-9 * time.frame_interval) t.push_back(time.end);
  return t;
}

RunReport run_case(const Case& c, const RunOptions& o) {
  const auto t_start = Clock::now();
  std::error_code ec;
  fs::create_directories(o.out / "particles", ec);
  if (ec) throw IoError(o.out.string() + ": cannot create the output folder: " + ec.message());

  write_file_atomic(o.out / "case.json", resolved_json(c, provenance(o.version, c)));
  write_file_atomic(o.out / "view.py", view_script(c.surface_enabled));
  Log log(o.out / "log.txt", o.console);
  const bool vtu = c.output.format == "vtu";
  const std::string ext = vtu ? "vtu" : "vtp";
  const ParticleFormat fmt = vtu ? ParticleFormat::Vtu : ParticleFormat::Vtp;

  Simulation sim(c.scene, o.threads);
  RunReport rep;
  rep.particles = sim.particles().size();
  const std::vector<double> times = frame_times(c.scene.time);
  const double dt = c.scene.time.dt;
  log.line("sph " + o.version + ": case " + c.scene.name + " (" + c.source.string() + ") -> " +
           o.out.string());
  log.line(std::to_string(rep.particles) + " particles, h = " +
           fixed(c.scene.particles.support_radius, 4) + " m, dt = " + fixed(dt, 6) + " s, " +
           std::to_string(times.size()) + " frames to t = " + fixed(times.back(), 3) + " s, " +
           std::to_string(o.threads) + " thread(s)");

  PvdCollection pvd(o.out / "particles.pvd");
  PvdCollection surface_pvd(o.out / "surface.pvd");
  auto write_frame = [&](std::size_t k, double t) {
    auto t0 = Clock::now();
    const std::string rel = "particles/" + frame_file_name(k, ext);
    write_particles(sim.particles(), o.out / rel, fmt, c.output.compress);
    pvd.add(t, rel);
    pvd.write();
    rep.output_seconds += since(t0);
    ++rep.frames;
    if (!c.surface_enabled) return;
    t0 = Clock::now();
    // In id order, as the file holds them: `sph surface OUT` then rebuilds the same mesh.
    Particles p = sim.particles();
    p.permute(id_order(p));
    SurfaceTimes st;
    SurfaceMesh mesh;
    try {
      mesh = surface_of(p, c.scene, c.surface, o.threads, &st);
    } catch (const std::length_error& e) {
      const std::string what = "surface of frame " + std::to_string(k) + " (t = " + fixed(t, 4) +
                               " s): " + e.what() + "; use a larger surface.cell_size (sph " +
                               "surface " + o.out.string() + " can redo the surfaces)";
      log.file_only(what);
      throw IoError(what);
    }
    surface_pvd.add(t, write_surface_frame(mesh, o.out, k, c.surface_output));
    surface_pvd.write();
    rep.surface_seconds += since(t0);
    rep.surface_triangles += mesh.triangles.size();
  };

  // Frames of an earlier run in this folder would be mistaken for this one's (a file series
  // opened by pattern): remove the files sph names NNNNNN.vtp/.vtu/.ply/.obj, nothing else.
  // A killed run also leaves the temporary files it was filling (vtk_io.h's temporary_for:
  // ".NAME.tmpPID"); they are never taken for frames (hidden, another extension) and go too.
  std::size_t stale = 0;
  for (const char* sub : {"", "particles", "surface"}) {
    if (!fs::is_directory(o.out / sub, ec)) continue;
    for (const auto& e : fs::directory_iterator(o.out / sub, ec)) {
      const std::string name = e.path().filename().string();
      const std::size_t tmp = name.rfind(".tmp");
      if (name.size() > 1 && name[0] == '.' && tmp != std::string::npos && tmp + 4 < name.size() &&
          std::all_of(name.begin() + long(tmp) + 4, name.end(), ::isdigit) &&
          name.substr(tmp + 4) != std::to_string(getpid())) {
        if (fs::remove(e.path(), ec)) ++stale;
        continue;
      }
      if (*sub == '\0') continue;
      const std::string stem = e.path().stem().string(), ext = e.path().extension().string();
      const bool ours = stem.size() >= 6 && std::all_of(stem.begin(), stem.end(), ::isdigit) &&
                        (ext == ".vtp" || ext == ".vtu" || ext == ".ply" || ext == ".obj");
      if (ours && fs::remove(e.path(), ec)) ++stale;
    }
  }
  for (const char* f : {"particles.pvd", "surface.pvd", "check.csv"})
    if (fs::remove(o.out / f, ec)) ++stale;
  if (stale)
    log.line("removed " + std::to_string(stale) + " file(s) of an earlier run in " +
             o.out.string());
  if (c.surface_enabled) {
    fs::create_directories(o.out / "surface", ec);
    if (ec) throw IoError((o.out / "surface").string() + ": cannot create: " + ec.message());
    surface_pvd.write();  // view.py opens it even if the first surface fails
  }

  // Step 0's densities and pressures belong in frame 0.
  sim.evaluate();
  {
    const StepLimits lim = sim.limits();
    if (dt > lim.min())
      log.line("warning: time.dt = " + std::to_string(dt) + " s exceeds the " + lim.limiting() +
               " limit " + std::to_string(lim.min()) +
               " s at t = 0 (sph info shows all limits); "
               "the run may go unstable");
  }
  write_frame(0, 0.0);
  if (o.observe) o.observe(sim);
  const auto t_loop = Clock::now();
  try {
    for (std::size_t k = 1; k < times.size(); ++k) {
      const double target = times[k];
      while (sim.time() < target - 1e-9 * dt) {
        if (o.stop && o.stop->load()) {
          const std::string where = "stopped by a signal at t = " + fixed(sim.time(), 4) +
                                    " s; kept " + std::to_string(rep.frames) + " frame(s) in " +
                                    (o.out / "particles.pvd").string();
          log.file_only(where);
          throw Interrupted(where);
        }
        const double remaining = target - sim.time();
        sim.step(remaining <= dt * (1 + 1e-9) ? remaining : dt);
        if (o.observe) o.observe(sim);
      }
      write_frame(k, target);
      if (o.progress) {
        const double wall = since(t_loop);
        const double rate = double(sim.steps()) / std::max(wall, 1e-9);
        const double left = wall / sim.time() * (times.back() - sim.time());
        log.progress("frame " + std::to_string(k) + "/" + std::to_string(times.size() - 1) +
                     "  t = " + fixed(sim.time(), 4) + " s  " + fixed(rate, 1) + " steps/s  left " +
                     clock_text(left));
      }
    }
  } catch (const UnstableError& e) {
    log.file_only("unstable: " + std::string(e.what()));
    log.file_only("kept " + std::to_string(rep.frames) +
                  " frame(s) up to t = " + fixed(rep.frames ? times[rep.frames - 1] : 0.0, 4) +
                  " s in " + (o.out / "particles.pvd").string());
    throw;
  }
  rep.steps = sim.steps();
  rep.simulated = sim.time();
  rep.wall_seconds = since(t_start);
  rep.phases = sim.phase_times();

  const PhaseTimes& p = rep.phases;
  const double total = p.total() + rep.output_seconds + rep.surface_seconds;
  auto part = [&](const char* name, double s) {
    return std::string(name) + " " + fixed(s, 2) + " s (" +
           fixed(100 * s / std::max(total, 1e-12), 0) + "%)";
  };
  log.line("done: " + std::to_string(rep.steps) + " steps, " + std::to_string(rep.frames) +
           " frames in " + fixed(rep.wall_seconds, 2) + " s; " +
           fixed(double(rep.steps) * double(rep.particles) / std::max(p.total(), 1e-12) /
                     o.threads / 1e6,
                 2) +
           " M particle-steps/s per thread");
  log.line("time per phase: " + part("neighbours", p.neighbours) + ", " +
           part("density", p.density) + ", " + part("forces", p.forces) + ", " +
           part("integration", p.integration) + ", " + part("output", rep.output_seconds) +
           (c.surface_enabled ? ", " + part("surface", rep.surface_seconds) : std::string()));
  {
    // What each declared model cost (the passes that evaluate it); undeclared ones never ran.
    std::string models;
    const ModelStats& ms = sim.model_stats();
    for (int k = 0; k < int(Model::kCount); ++k)
      if (ms.evaluations[k] > 0)
        models += (models.empty() ? "" : ", ") + std::string(model_name(Model(k))) + " " +
                  fixed(ms.seconds[k], 2) + " s";
    log.line("models: " + models);
    if (sim.emitted_particles() > 0)
      log.line("emitters added " + std::to_string(sim.emitted_particles()) + " particles (" +
               std::to_string(sim.particles().size()) + " at the end)");
  }
  if (c.surface_enabled)
    log.line("surface: " + std::to_string(rep.frames) + " frames, " +
             std::to_string(rep.surface_triangles) + " triangles -> " +
             (o.out / "surface.pvd").string() + " (sph check " + o.out.string() +
             " certifies them)");
  return rep;
}

}  // namespace sph::io
