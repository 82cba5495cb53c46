// recur_output.h: writing the output: tiles of steps transposed in registers and stored as whole
// cache lines of the samples-contiguous (rows, k+1) output (float32; float16 as 32-byte runs).
//
// A part of recur.cc's one translation unit (its anonymous namespace: internal linkage),
// in its own file by what it holds; recur.cc includes it. tests/test_native.py checks the
// kernels bitwise against the XLA loop.

#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "recur_arith.h"

namespace {

// -- writing the output ------------------------------------------------------------------

// G groups of L lanes stepped together (more independent chains to hide a step's latency).
// Measured one thread, 4096 x 1025 float32 with 512-bit vectors: G = 1 0.89 ms, G = 2
// 1.00 ms, G = 4 2.12 ms (register spills); in XLA on two threads G = 1 was also ahead.
constexpr int G = 1;

// A tile: v[j][l] is step j of lane l (one vector store per step).
template <typename T, int L> struct Tile { alignas(64) T v[L][G * L]; };

#if defined(__AVX512F__)
// 16 x 16 transpose in registers: r[j] (step j, 16 lanes) -> r[l] (lane l, 16 steps)
inline void transpose16(__m512* r) {
  __m512 u[16];
  for (int j = 0; j < 16; j += 2) {                 // 32-bit interleave of row pairs
    u[j] = _mm512_unpacklo_ps(r[j], r[j + 1]);
    u[j + 1] = _mm512_unpackhi_ps(r[j], r[j + 1]);
  }
  for (int j = 0; j < 16; j += 4)                   // 64-bit interleave
    for (int h = 0; h < 2; ++h) {
      __m512d a = _mm512_castps_pd(u[j + h]), b = _mm512_castps_pd(u[j + h + 2]);
      r[j + 2 * h] = _mm512_castpd_ps(_mm512_unpacklo_pd(a, b));
      r[j + 2 * h + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(a, b));
    }
  for (int q = 0; q < 2; ++q)                       // 128-bit blocks
    for (int m = 0; m < 4; ++m) {
      u[8 * q + m] = _mm512_shuffle_f32x4(r[8 * q + m], r[8 * q + 4 + m], 0x88);
      u[8 * q + 4 + m] = _mm512_shuffle_f32x4(r[8 * q + m], r[8 * q + 4 + m], 0xdd);
    }
  for (int m = 0; m < 8; ++m) {                     // 256-bit halves
    r[m] = _mm512_shuffle_f32x4(u[m], u[8 + m], 0x88);
    r[8 + m] = _mm512_shuffle_f32x4(u[m], u[8 + m], 0xdd);
  }
}

// Rows of float32 written by whole aligned cache lines. The rows are k+1 floats long, so
// they start at any offset in a line; each row keeps the previous tile's 16 samples and
// writes the aligned line that ends inside the current tile (one two-source permute).
// Unaligned stores each wrote two partial lines, and with k+1 near a multiple of 1024 the
// rows of a group (~4 KB apart) share cache sets, so the partial lines were evicted and
// read back: measured 1.7-2.1 ms against 0.7 ms for a plain fill, one thread, 4096 x 1025.
struct LineRows {
  float* row[16];
  int d[16];                // samples of the line that precede the current tile
  __m512i idx[16];
  __m512 carry[16];

  void init(float* const* rows, int64_t n0) {
    for (int l = 0; l < 16; ++l) {
      row[l] = rows[l];
      d[l] = static_cast<int>((reinterpret_cast<uintptr_t>(rows[l]) / sizeof(float) + n0) % 16);
      idx[l] = _mm512_add_epi32(_mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0),
                                _mm512_set1_epi32(16 - d[l]));
    }
  }
  void put(const float* const* steps, int64_t n0, bool first) {
    __m512 r[16];
    for (int j = 0; j < 16; ++j) r[j] = _mm512_load_ps(steps[j]);
    transpose16(r);
    for (int l = 0; l < 16; ++l) {
      __m512 line = _mm512_permutex2var_ps(carry[l], idx[l], r[l]);
      float* at = row[l] + n0 - d[l];            // 64-byte aligned
      if (first)
        _mm512_mask_store_ps(at, static_cast<__mmask16>(0xFFFFu << d[l]), line);
      else
        _mm512_store_ps(at, line);
      carry[l] = r[l];
    }
  }
  void flush(int64_t n0_last) {                   // the carried samples past the last line
    for (int l = 0; l < 16; ++l)
      _mm512_mask_storeu_ps(row[l] + n0_last, static_cast<__mmask16>(0xFFFFu << (16 - d[l])), carry[l]);
  }
};
#endif

#if defined(__AVX512F__) && ACCURACY_F16
// A tile of 32 steps x 32 lanes of float16 to 32 rows, as four 16 x 16 blocks: each
// step's 16 values widened to 32-bit containers (bits unchanged), transposed as float32
// is, narrowed back and stored as one 32-byte run a row (unaligned: rows are 2 (k+1)
// bytes apart). Only lanes < ``lanes`` are stored.
inline void put_half_tile(const _Float16 (*v)[32], _Float16* const* row, int64_t n0, int lanes) {
  for (int h = 0; h < 2; ++h) {             // lanes 16 h ..
    if (16 * h >= lanes) break;
    for (int q = 0; q < 2; ++q) {           // steps 16 q ..
      __m512 r[16];
      for (int j = 0; j < 16; ++j)
        r[j] = _mm512_castsi512_ps(_mm512_cvtepu16_epi32(
            _mm256_load_si256(reinterpret_cast<const __m256i*>(v[16 * q + j] + 16 * h))));
      transpose16(r);
      for (int l = 0; l < 16 && 16 * h + l < lanes; ++l)
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(row[16 * h + l] + n0 + 16 * q),
                            _mm512_cvtepi32_epi16(_mm512_castps_si512(r[l])));
    }
  }
}
#endif

template <class X, class = void> struct has_prepare : std::false_type {};
template <class X> struct has_prepare<X, std::void_t<decltype(std::declval<X&>().prepare(int64_t{}))>> : std::true_type {};

}  // namespace
