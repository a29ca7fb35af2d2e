// Particle files and collections for ParaView, through VTK's XML writers and readers.
//
// Particles are written in id order (point k is the particle with id k, whatever order the
// solver keeps them in), positions as float32 points with one vertex cell each so ParaView draws
// them, every field of Particles::fields() as point data. Binary appended data, optionally
// zlib-compressed. Every file is written under a temporary name in the same folder and renamed
// into place, so a reader never sees half a file.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/particles.h"

namespace sph::io {

// A file could not be written (disk full, folder gone) or read. app/ exits with status 4.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An input file (or folder) that is missing, cut short, malformed or not usable as given: bad
// input rather than a failure of the machine. app/ exits with status 2. The readers below
// throw only this.
class BadFileError : public IoError {
 public:
  using IoError::IoError;
};

enum class ParticleFormat { Vtp, Vtu };

// The permutation that puts particles in id order (new[i] = old[order[i]]) when their ids are
// 0..n-1; the identity otherwise. Files hold particles in this order.
std::vector<uint32_t> id_order(const Particles& particles);

// file must end in .vtp or .vtu, matching format. Throws IoError.
void write_particles(const Particles& particles, const std::filesystem::path& file,
                     ParticleFormat format, bool compress);

// Reads a .vtp or .vtu: points, and the arrays velocity, density, pressure, id where present
// (other numeric arrays of one name each become registered fields). Throws BadFileError when
// the file is missing, truncated or malformed, whatever its bytes.
Particles read_particles(const std::filesystem::path& file);

// The checks read_particles makes before parsing, cheap enough to run on every frame of a series
// before any output is written: the file exists, is .vtp or .vtu, starts as a VTK XML file of
// that type and ends with its closing tag. Throws BadFileError.
void check_particle_file(const std::filesystem::path& file);

// The hidden sibling of file that a writer fills first (unique to this process), and the rename
// that puts it in place (removing the temporary and throwing IoError if that fails).
std::filesystem::path temporary_for(const std::filesystem::path& file);
void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& file);

// "000042.vtp": the name of frame k of a series.
std::string frame_file_name(std::size_t k, const std::string& ext);

// Writes text to file through a temporary name and a rename. Throws IoError.
void write_file_atomic(const std::filesystem::path& file, const std::string& text);

// A ParaView .pvd collection: one DataSet per frame with its simulated time. write() rewrites the
// whole file (atomically), so ParaView can open a run that is still going.
class PvdCollection {
 public:
  explicit PvdCollection(std::filesystem::path file) : file_(std::move(file)) {}
  // relative: path of the frame's file relative to the .pvd's folder.
  void add(double time, const std::string& relative);
  void write() const;
  std::size_t size() const { return entries_.size(); }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::vector<std::pair<double, std::string>> entries_;
};

}  // namespace sph::io
