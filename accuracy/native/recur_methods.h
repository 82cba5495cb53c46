// recur_methods.h: the methods' per-lane state and steps, term for term the Python step functions
// of accuracy/methods/ (demoivre, singleton, chebyshev, reinsch, the parallel prefix).
//
// A part of recur.cc's one translation unit (its anonymous namespace: internal linkage),
// in its own file by what it holds; recur.cc includes it. tests/test_native.py checks the
// kernels bitwise against the XLA loop.

#pragma once

#include <cstdint>

#include "recur_arith.h"

namespace {

// -- the methods (the Python step functions in accuracy/methods/, term for term) --------

// demoivre.py: zr, zi = zr c - zi s, zr s + zi c;  I = wa zr + wt zi
template <typename T, int L> struct DeMoivre {
  static constexpr int Params = 4, Heads = 1;
  T zr[L], zi[L], c[L], s[L], wa[L], wt[L];
  void load(int l, const S<T>* const* p, int64_t i) {
    wa[l] = ld<T>(p[0], i); wt[l] = ld<T>(p[1], i); c[l] = ld<T>(p[2], i); s[l] = ld<T>(p[3], i); zr[l] = 1; zi[l] = 0;
  }
  void step(T* y) {
    LANES(T, L, {
      T r = fma_(zr[l], c[l], -(zi[l] * s[l]));
      T q = fma_(zr[l], s[l], zi[l] * c[l]);
      zr[l] = r; zi[l] = q;
      y[l] = fma_(wa[l], r, wt[l] * q);
    });
  }
};

// singleton.py: c, s = c - (a c + b s), s - (a s - b c);  I = wa c + wt s
template <typename T, int L> struct Singleton {
  static constexpr int Params = 4, Heads = 1;
  T zc[L], zs[L], a[L], b[L], wa[L], wt[L];
  void load(int l, const S<T>* const* p, int64_t i) {
    wa[l] = ld<T>(p[0], i); wt[l] = ld<T>(p[1], i); a[l] = ld<T>(p[2], i); b[l] = ld<T>(p[3], i); zc[l] = 1; zs[l] = 0;
  }
  void step(T* y) {
    LANES(T, L, {
      T c = zc[l] - fma_(a[l], zc[l], b[l] * zs[l]);
      T s = zs[l] - fma_(a[l], zs[l], -(b[l] * zc[l]));
      zc[l] = c; zs[l] = s;
      y[l] = fma_(wa[l], c, wt[l] * s);
    });
  }
};

// chebyshev.py: I(n+1) = 2 cos(phi) I(n) - I(n-1)
template <typename T, int L> struct Chebyshev {
  static constexpr int Params = 3, Heads = 2;   // I(0), I(1), 2 cos(phi)
  T prev[L], cur[L], two_c[L];
  void load(int l, const S<T>* const* p, int64_t i) { prev[l] = ld<T>(p[0], i); cur[l] = ld<T>(p[1], i); two_c[l] = ld<T>(p[2], i); }
  void step(T* y) {
    LANES(T, L, {
      T nxt = fma_(two_c[l], cur[l], -prev[l]);
      prev[l] = cur[l]; cur[l] = nxt; y[l] = nxt;
    });
  }
};

// reinsch.py: d = d + lambda I;  I = I + d
template <typename T, int L> struct Reinsch {
  static constexpr int Params = 4, Heads = 2;   // I(0), I(1), d(1), lambda
  T d[L], cur[L], lam[L];
  void load(int l, const S<T>* const* p, int64_t i) { cur[l] = ld<T>(p[1], i); d[l] = ld<T>(p[2], i); lam[l] = ld<T>(p[3], i); }
  void step(T* y) {
    LANES(T, L, {
      T dn = fma_(lam[l], cur[l], d[l]);
      T nxt = cur[l] + dn;
      d[l] = dn; cur[l] = nxt; y[l] = nxt;
    });
  }
};

// prefix.py: Z_n = Z_1 ... Z_n (every Z_j = Z) by the Ladner-Fischer odd/even scan, the
// same products in the same order as prefix_products; I = wa Re(Z_n) + wt Im(Z_n).
// On a constant sequence (every x_i = P) the scan's pair products are all P P, so each
// level computes that once: the values are the tree's, bitwise, with half its products.
// prepare() runs the scan below the top level; step() forms the top level's outputs.
template <typename T, int L> struct Prefix {
  static constexpr int Params = 4, Heads = 1;
  T c[L], s[L], wa[L], wt[L];
  int64_t at = 0, half = 0;
  T* sub_re = nullptr;      // Z^2 scanned: sub[i] is the scan's output 2i + 1, i < half
  T* sub_im = nullptr;
  static std::vector<T>& buffer() { static thread_local std::vector<T> b; return b; }

  void load(int l, const S<T>* const* p, int64_t i) { wa[l] = ld<T>(p[0], i); wt[l] = ld<T>(p[1], i); c[l] = ld<T>(p[2], i); s[l] = ld<T>(p[3], i); }

  // a b, the first factor's product fused (prefix._cmul: ar br - ai bi, ar bi + ai br)
  __attribute__((always_inline)) static void cmul(const T* ar, const T* ai, const T* br, const T* bi,
                                                  T* zr, T* zi) {
    LANES(T, L, {
      T a = ar[l], b = ai[l], x = br[l], y = bi[l];
      zr[l] = fma_(a, x, -(b * y));
      zi[l] = fma_(a, y, b * x);
    });
  }
  // re/im[i] (i < n): the scan of n copies of P; scratch holds 2 n L values. (Writing
  // the odd outputs in place at doubling strides instead of copying them measured slower:
  // 2.0-2.9 ms against 1.4 ms, 4096 x 1025 float32.)
  static void scan_const(const T* pr, const T* pi, int64_t n, T* re, T* im, T* scratch) {
    if (n == 0) return;
    std::memcpy(re, pr, L * sizeof(T)); std::memcpy(im, pi, L * sizeof(T));   // even[0] = x[0]
    if (n == 1) return;
    const int64_t m = n / 2;
    alignas(64) T qr[L], qi[L];
    cmul(pr, pi, pr, pi, qr, qi);                                  // every pair: P P
    T* sr = scratch; T* si = scratch + m * L;
    scan_const(qr, qi, m, sr, si, scratch + 2 * m * L);           // the odd outputs
    for (int64_t i = 0; i < m; ++i) {
      std::memcpy(re + (2 * i + 1) * L, sr + i * L, L * sizeof(T));
      std::memcpy(im + (2 * i + 1) * L, si + i * L, L * sizeof(T));
    }
    for (int64_t j = 1; j <= (n - 1) / 2; ++j)                     // even: odd[j-1] x[2j]
      cmul(sr + (j - 1) * L, si + (j - 1) * L, pr, pi, re + 2 * j * L, im + 2 * j * L);
  }
  void prepare(int64_t steps) {
    at = 0; half = steps / 2;
    auto& buf = buffer();
    buf.resize(static_cast<size_t>(6 * (half + 1) * L));
    sub_re = buf.data(); sub_im = sub_re + half * L;
    if (half == 0) return;
    alignas(64) T qr[L], qi[L];
    cmul(c, s, c, s, qr, qi);
    scan_const(qr, qi, half, sub_re, sub_im, sub_im + half * L);
  }
  void step(T* y) {                                               // output `at` of the top level
    alignas(64) T zr[L], zi[L];
    const T *r = zr, *i = zi;
    if (at == 0) { r = c; i = s; }
    else if (at % 2) { r = sub_re + (at / 2) * L; i = sub_im + (at / 2) * L; }
    else cmul(sub_re + (at / 2 - 1) * L, sub_im + (at / 2 - 1) * L, c, s, zr, zi);
    LANES(T, L, { y[l] = fma_(wa[l], r[l], wt[l] * i[l]); });
    ++at;
  }
};

}  // namespace
