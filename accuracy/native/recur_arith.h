// recur_arith.h: the arithmetic of the kernels' formats: the lane loops, fused multiply-adds as XLA
// fuses them, float16 (AVX512-FP16) and bfloat16 (float32 operations, each rounded), and how
// each is stored in the arrays XLA passes.
//
// A part of recur.cc's one translation unit (its anonymous namespace: internal linkage),
// in its own file by what it holds; recur.cc includes it. tests/test_native.py checks the
// kernels bitwise against the XLA loop.

#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace {

// The lane loops are independent across lanes; "omp simd" (-fopenmp-simd: no OpenMP
// runtime) has GCC vectorize them whatever its cost model says. Left to it, whether it
// vectorized Reinsch's float32 step changed with unrelated edits elsewhere in this file
// (measured: 0.7 ms, then 2.2 ms, 4096 x 1025). Not for BF (below), whose loops GCC
// vectorizes better by itself (forced: demoivre 2.4 -> 16.6 ms).
struct BF;
template <typename T, int L, typename F> __attribute__((always_inline)) inline void each_lane(F&& f) {
  if constexpr (std::is_same<T, BF>::value) {
    for (int l = 0; l < L; ++l) f(l);
  } else {
    _Pragma("omp simd") for (int l = 0; l < L; ++l) f(l);
  }
}
#define LANES(T, L, ...) each_lane<T, L>([&](int l) __attribute__((always_inline)) __VA_ARGS__)

template <typename T> inline T fma_(T a, T b, T c) { return std::fma(a, b, c); }

#if defined(__AVX512FP16__)
// float16 as XLA computes it on a CPU with AVX512-FP16: natively, each operation rounded to
// float16 and the fused multiply-adds single-rounding float16 ones (vfmadd...ph)
#define ACCURACY_F16 1
inline _Float16 fma_(_Float16 a, _Float16 b, _Float16 c) { return __builtin_fmaf16(a, b, c); }
#else
#define ACCURACY_F16 0
#endif

// bfloat16 as XLA computes it on the CPU: each operation in float32, its result rounded to
// bfloat16 (the optimized HLO converts after every multiply, add and subtract, and fuses
// no multiply-add); so a "fused" a b + c is two roundings here. Rounding is to nearest
// even on the bits; the float32 operations themselves flush subnormals as the calling
// thread's mode says, as XLA's do. tests/test_native.py checks it bitwise.
struct BF {
  float v;
  BF() = default;
  constexpr BF(float x) : v(x) {}
  static float round(float x) {
    uint32_t u;
    std::memcpy(&u, &x, 4);
    uint32_t r = (u + 0x7FFFu + ((u >> 16) & 1u)) & 0xFFFF0000u;
    r = (x != x) ? (u | 0x00400000u) & 0xFFFF0000u : r;      // NaN stays NaN
    float y;
    std::memcpy(&y, &r, 4);
    return y;
  }
};
inline BF operator*(BF a, BF b) { return BF(BF::round(a.v * b.v)); }
inline BF operator+(BF a, BF b) { return BF(BF::round(a.v + b.v)); }
inline BF operator-(BF a, BF b) { return BF(BF::round(a.v - b.v)); }
inline BF operator-(BF a) { return BF(-a.v); }
inline BF fma_(BF a, BF b, BF c) { return BF(BF::round(BF::round(a.v * b.v) + c.v)); }

// how a compute type is stored in the arrays XLA passes: itself, or bfloat16's 16 bits
template <typename T> struct Storage {
  using type = T;
  static T load(T x) { return x; }
  static T store(T x) { return x; }
};
template <> struct Storage<BF> {
  using type = uint16_t;
  static BF load(uint16_t x) { uint32_t u = uint32_t{x} << 16; float f; std::memcpy(&f, &u, 4); return BF(f); }
  static uint16_t store(BF x) { uint32_t u; std::memcpy(&u, &x.v, 4); return static_cast<uint16_t>(u >> 16); }
};
template <typename T> using S = typename Storage<T>::type;
template <typename T> inline T ld(const S<T>* p, int64_t i) { return Storage<T>::load(p[i]); }

}  // namespace
