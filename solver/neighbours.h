// Per-particle neighbour lists: written by the density pass (which finds the neighbours while it
// sums the density), read by every later pass of the same step. This header is the one access
// path: a pass that needs particle i's neighbours asks list(chunk, i) and reads it with
// for_each() (scalar) or index8() (eight at a time); nothing else knows the storage.
//
// Storage, chosen for memory (the lists were most of the solver's bytes per particle):
//  * particles are cut into chunks of consecutive indices; a chunk is filled by one task, so
//    chunks fill in parallel with no shared growth, and its lists lie back to back in one
//    buffer of uint16_t;
//  * particle i's list holds its neighbours j != i with |x_i - x_j| <= h, ascending. It is stored
//    as j - base_i in 16 bits, base_i the first grid candidate of i (every neighbour lies between
//    base_i and base_i + span_i, span_i the candidates' index range). A particle whose span does
//    not fit 16 bits (a scene spread so thin that a few z-layers of cells hold over 65k
//    particles) is stored "wide": its j in 32 bits, two uint16_t slots each, flagged in base's
//    top bit. Each particle costs 8 bytes of offsets plus 2 bytes per neighbour (4 if wide).
//  * every buffer keeps 16 slots of slack past its last list, so index8() may read 8 entries
//    past any list's end (a vector loop masks them off).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace sph {

class NeighbourLists {
 public:
  static constexpr uint32_t kWide = 0x80000000u;  // in base: the list is 32-bit
  static constexpr std::size_t kSlack = 16;       // uint16_t slots kept past the last list

  // One particle's list, as the passes read it.
  struct List {
    const uint16_t* data;
    uint32_t count;  // neighbours
    uint32_t base;   // j = base + data[k] (narrow); the wide flag is cleared here
    bool wide;
    uint32_t operator[](uint32_t k) const {
      if (!wide) return base + data[k];
      uint32_t j;
      std::memcpy(&j, data + 2 * std::size_t(k), sizeof j);
      return j;
    }
    template <class F>
    void for_each(F&& f) const {
      for (uint32_t k = 0; k < count; ++k) f((*this)[k]);
    }
#if defined(__AVX2__)
    // Entries k .. k + 7 as eight 32-bit indices; lanes past count hold garbage (mask them).
    __m256i index8(uint32_t k) const {
      if (!wide)
        return _mm256_add_epi32(
            _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + k))),
            _mm256_set1_epi32(int(base)));
      return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(data + 2 * std::size_t(k)));
    }
#endif
  };

  // Cuts particles 0 .. n into `chunks` chunks of consecutive indices (n * q / chunks ...).
  void reset(std::size_t n, std::size_t chunks) {
    chunk_start_.resize(chunks + 1);
    for (std::size_t q = 0; q <= chunks; ++q)
      chunk_start_[q] = static_cast<uint32_t>(n * q / chunks);
    buffers_.resize(chunks);
    begin_.resize(n + 1);
    base_.resize(n);
    end_.resize(chunks);
  }
  std::size_t chunks() const { return buffers_.size(); }
  uint32_t chunk_begin(std::size_t q) const { return chunk_start_[q]; }
  uint32_t chunk_end(std::size_t q) const { return chunk_start_[q + 1]; }

  List list(std::size_t q, uint32_t i) const {
    const uint32_t b = begin_[i];
    const uint32_t e = i + 1 < chunk_start_[q + 1] ? begin_[i + 1] : end_[q];
    const bool wide = (base_[i] & kWide) != 0;
    return {buffers_[q].data() + b, wide ? (e - b) / 2 : e - b, base_[i] & ~kWide, wide};
  }
  // Some particle has a neighbour.
  bool any() const {
    for (uint32_t used : end_)
      if (used > 0) return true;
    return false;
  }
  std::size_t memory_bytes() const {
    std::size_t b = (chunk_start_.capacity() + begin_.capacity() + base_.capacity() +
                     end_.capacity()) * sizeof(uint32_t);
    for (const auto& buf : buffers_) b += buf.capacity() * sizeof(uint16_t);
    return b;
  }

  // Writing, for the density pass: one Writer per chunk, particles in order. For each particle,
  // start(i, base, span, candidates) returns where to store (room for every candidate plus the
  // slack, so a vector store of 8 needs no check) and whether the list is wide; finish(i, end)
  // takes the pointer one past its last entry.
  class Writer {
   public:
    Writer(NeighbourLists& lists, std::size_t q) : l_(lists), q_(q) {}
    uint16_t* start(uint32_t i, uint32_t base, uint32_t span, std::size_t candidates,
                    bool& wide) {
      wide = span > 0xFFFFu;
      std::vector<uint16_t>& buf = l_.buffers_[q_];
      const std::size_t need = used_ + (wide ? 2 : 1) * candidates + kSlack;
      if (buf.size() < need) {
        // reserve() takes exactly what it is asked for (resize() alone would double).
        if (buf.capacity() < need) buf.reserve(need + need / 8);
        buf.resize(buf.capacity());
      }
      l_.begin_[i] = static_cast<uint32_t>(used_);
      l_.base_[i] = wide ? kWide : base;
      return buf.data() + used_;
    }
    void finish(const uint16_t* end) {
      used_ = static_cast<std::size_t>(end - l_.buffers_[q_].data());
    }
    ~Writer() { l_.end_[q_] = static_cast<uint32_t>(used_); }

   private:
    NeighbourLists& l_;
    std::size_t q_;
    std::size_t used_ = 0;
  };

 private:
  std::vector<uint32_t> chunk_start_;
  std::vector<std::vector<uint16_t>> buffers_;
  std::vector<uint32_t> begin_;  // particle i's list starts at buffers_[q][begin_[i]]
  std::vector<uint32_t> base_;   // its base, or kWide
  std::vector<uint32_t> end_;    // one past the last list of chunk q
};

}  // namespace sph
