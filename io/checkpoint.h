// Checkpoints: a simulation's complete state in one binary file, so `sph run --resume OUT`
// continues a stopped run and writes the same bytes as a run that never stopped.
//
// Format, version 1 (every number in the writing machine's byte order, which the endianness
// marker lets a reader check):
//   char[8] magic "SPHCKPT\0"      u32 format version      u32 endianness marker 0x01020304
//   u64 file size in bytes         str case (the resolved case JSON, without provenance)
//   u64 frame index                f64 frame time, s       f64 simulated time, s   i64 steps
//   u32 scalar count, then per scalar: str name, f64 value
//   u64 particle count             u32 field count, then per field:
//       str name, u32 components, u32 type (1 float32, 2 int32), count * components values
//   u32 CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320) of every byte before it
// where str is a u32 byte length and the bytes. The fields are position, velocity,
// acceleration, density, pressure, id, then the registered fields, all in the solver's stored
// order (see SimulationState).
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "solver/simulation.h"

namespace sph::io {

// A checkpoint that cannot be used: missing, truncated, corrupt, of another format version or
// byte order, or of another case. The message names the file and what is wrong. app/ exits with
// status 2: it is bad input to --resume.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr uint32_t kCheckpointVersion = 1;

struct Checkpoint {
  std::string case_json;  // resolved_json() of the case, without provenance: its identity
  std::size_t frame = 0;  // the frame written last before the checkpoint
  double frame_time = 0;  // that frame's time, s (the state's may be later: a stop between frames)
  SimulationState state;
};

// CRC-32 as in zlib, gzip and PNG (CRC-32/ISO-HDLC: reflected 0xEDB88320, init and final xor
// 0xFFFFFFFF). crc: the value of the bytes before, for running sums.
uint32_t crc32(std::string_view bytes, uint32_t crc = 0);

// Writes the checkpoint under a temporary name, flushes it to the disk (fsync) and renames it
// into place, so a kill or power cut leaves the previous file or the whole new one. Throws IoError.
void write_checkpoint(const Checkpoint& c, const std::filesystem::path& file);

// Reads and validates everything (magic, version, byte order, size, CRC-32, structure). Throws
// CheckpointError naming the file and what is wrong.
Checkpoint read_checkpoint(const std::filesystem::path& file);

// Whether a file starts with the checkpoint magic: one sph wrote, so one sph may delete.
bool looks_like_checkpoint(const std::filesystem::path& file);

// OUT/checkpoints/NNNNNN.ckpt, NNNNNN the frame.
std::filesystem::path checkpoint_file(const std::filesystem::path& out, std::size_t frame);

// The checkpoint files in OUT/checkpoints named as checkpoint_file() names them, newest
// (highest frame) first.
std::vector<std::filesystem::path> list_checkpoints(const std::filesystem::path& out);

}  // namespace sph::io
