// Native CPU kernels for the recurrences, called from XLA through its FFI.
//
// Why: XLA on the CPU runs a loop of k steps as k small kernel launches (about 8-13 us a
// step, paper/performance.md), several times the cost of writing the output. Here one call runs
// the whole recurrence: 16 scanlines (float32 and bfloat16, which computes in float32;
// 8 for float64, 32 for float16) in the lanes of a SIMD register, the steps in order,
// tiles of steps transposed in registers and stored as whole cache lines of the
// samples-contiguous (rows, k+1) output (float32; float16 as 32-byte runs, the other
// formats a sample at a time), the blocks of rows split over XLA's intra-op thread pool.
//
// Rounding: every step is the method's own expression, with the fused multiply-adds that
// XLA's CPU compiler (LLVM's contraction: the first product of a + or - is fused) puts
// in the pure-XLA loop, written out with std::fma; the file is compiled with
// -ffp-contract=off so that the compiler adds no others. tests/test_native.py checks the
// results bitwise against the XLA loop. Subnormals: the calling thread's mode (XLA's).
//
// Each method is a struct of per-lane state with load (one lane's parameters) and step
// (one step on all lanes, writing that step's sample); the first Heads samples are the
// first Heads parameters.
// demoivre-blocked, two short recurrences and a product, has its own (Blocked, below).
//
// The files: recur_arith.h (the formats' arithmetic and storage), recur_methods.h (the
// methods' steps), recur_output.h (tiles and lines of the output); here, a block of rows
// through all its samples, the rows over the thread pool, demoivre-blocked and the XLA
// handlers. One translation unit (recur.cc includes the others).

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "xla/ffi/api/ffi.h"

#include "recur_arith.h"     // the formats' arithmetic and storage
#include "recur_methods.h"   // the methods, step by step
#include "recur_output.h"    // tiles and lines of the output

namespace ffi = xla::ffi;

namespace {

// -- one block of G L rows, all samples --------------------------------------------------

// Lane l of a block is row r0 + l rs (idle lanes, past ``lanes``, repeat row r0 unstored).

#if defined(__AVX512F__)
// The first ``count`` steps of a tile (v[j], j < count; the rest unread) to the rows, lane l
// to row[l] + n0 onwards, ``count`` samples a row by one masked store (lanes < ``lanes``).
inline void put_partial(const float (*v)[16], float* const* row, int64_t n0, int count, int lanes) {
  __m512 r[16];
  for (int j = 0; j < 16; ++j) r[j] = j < count ? _mm512_load_ps(v[j]) : _mm512_setzero_ps();
  transpose16(r);
  const __mmask16 mask = static_cast<__mmask16>((1u << count) - 1u);
  for (int l = 0; l < lanes; ++l) _mm512_mask_storeu_ps(row[l] + n0, mask, r[l]);
}
#endif

// A row no longer than a tile (n <= L): its heads and steps all in one tile. float32
// with AVX-512 writes it by one transpose and a masked store a row (put_partial): the
// block's rows are contiguous there (run_rows: rs = 1), so its stores are one run of
// lanes n samples. Elsewhere a sample at a time, as before. Same values either way.
template <template <typename, int> class M, typename T, int W>
void run_short(M<T, W>& m, const S<T>* const* p, S<T>* const* row, int64_t n, int64_t r0, int64_t rs,
               int lanes) {
  constexpr int L = 64 / sizeof(T);
  static_assert(W == L, "one group of lanes");
  const int heads = static_cast<int>(std::min<int64_t>(M<T, W>::Heads, n));
  Tile<T, L> tile;
  for (int h = 0; h < heads; ++h)
    for (int l = 0; l < W; ++l) tile.v[h][l] = ld<T>(p[h], r0 + (l < lanes ? l : 0) * rs);
  for (int j = heads; j < n; ++j) m.step(tile.v[j]);
#if defined(__AVX512F__)
  if constexpr (std::is_same<T, float>::value) {
    put_partial(tile.v, row, 0, static_cast<int>(n), lanes);
    return;
  }
#endif
  for (int l = 0; l < lanes; ++l)
    for (int j = 0; j < n; ++j) row[l][j] = Storage<T>::store(tile.v[j][l]);
}

template <template <typename, int> class M, typename T>
void run_block(const S<T>* const* p, S<T>* out, int64_t n, int64_t r0, int64_t rs, int lanes) {
  constexpr int L = 64 / sizeof(T), W = G * L;
  constexpr bool lines_ok = std::is_same<T, float>::value;   // LineRows writes float32 rows
#if defined(__AVX512F__) && ACCURACY_F16
  constexpr bool half_ok = std::is_same<T, _Float16>::value && G == 1;   // put_half_tile
#else
  constexpr bool half_ok = false;
#endif
  M<T, W> m;
  S<T>* row[W];
  if (rs == 1 && lanes == W) {              // contiguous rows: vector loads
    LANES(T, W, { m.load(l, p, r0 + l); });
  } else {
    for (int l = 0; l < W; ++l) m.load(l, p, r0 + (l < lanes ? l : 0) * rs);
  }
  for (int l = 0; l < W; ++l) row[l] = out + (r0 + (l < lanes ? l : 0) * rs) * n;
  const int64_t heads = std::min<int64_t>(M<T, W>::Heads, n);
  if constexpr (has_prepare<M<T, W>>::value) m.prepare(n - heads);
  if constexpr (G == 1) {
    if (n <= L) return run_short<M, T, W>(m, p, row, n, r0, rs, lanes);
  }
  for (int l = 0; l < lanes; ++l)
    for (int64_t h = 0; h < heads; ++h) row[l][h] = p[h][r0 + l * rs];
  Tile<T, L> tile;
  int vec_groups = 0;                       // groups written by LineRows, the rest scalar
#if defined(__AVX512F__)
  LineRows lines[G];
  if constexpr (lines_ok) {
    vec_groups = lanes / L;
    for (int g = 0; g < vec_groups; ++g) lines[g].init(row + g * L, heads);
  }
#endif
  const int vec_lanes = half_ok ? lanes : vec_groups * L;   // lanes the vector stores write
  int64_t n0 = heads;
  for (; n0 + L <= n; n0 += L) {            // whole tiles
    for (int j = 0; j < L; ++j) m.step(tile.v[j]);
#if defined(__AVX512F__)
    if constexpr (lines_ok) {
      for (int g = 0; g < vec_groups; ++g) {
        const float* steps[16];
        for (int j = 0; j < 16; ++j) steps[j] = tile.v[j] + 16 * g;
        lines[g].put(steps, n0, n0 == heads);
      }
    }
#if ACCURACY_F16
    if constexpr (half_ok) put_half_tile(tile.v, row, n0, lanes);
#endif
#endif
    for (int l = vec_lanes; l < lanes; ++l)
      for (int j = 0; j < L; ++j) row[l][n0 + j] = Storage<T>::store(tile.v[j][l]);
  }
#if defined(__AVX512F__)
  if constexpr (lines_ok) {
    if (n0 > heads)
      for (int g = 0; g < vec_groups; ++g) lines[g].flush(n0 - L);
  }
#endif
  const int rest = static_cast<int>(n - n0);   // a last, partial tile
  for (int j = 0; j < rest; ++j) m.step(tile.v[j]);
#if defined(__AVX512F__)
  if constexpr (lines_ok && G == 1) {           // one transpose, a masked store a row
    if (rest > 0) put_partial(tile.v, row, n0, rest, lanes);
    return;
  }
#endif
  for (int l = 0; l < lanes; ++l)
    for (int j = 0; j < rest; ++j) row[l][n0 + j] = Storage<T>::store(tile.v[j][l]);
}

// -- rows split over the thread pool -------------------------------------------------------

// The rows a block steps together: rs rows apart, rs chosen so that the lanes' lines of one
// tile fall in as many distinct L1 sets (64 sets of 64 bytes) as possible. Contiguous rows
// of 1025 floats are 4100 bytes apart and all map to one or two sets (conflict misses);
// measured one thread, 4096 x 1025: 1.45 ms contiguous, 0.98 ms two rows apart, against
// 0.94 ms for 1000-float rows, which spread by themselves.
inline int64_t row_step(int64_t rows, int64_t bytes_per_row, int lanes) {
  int64_t best = 1, best_sets = -1;
  for (int64_t rs = 1; rs <= 16 && rs * lanes <= rows; ++rs) {
    uint64_t used[1] = {0};
    int sets = 0;
    for (int l = 0; l < lanes; ++l) {
      int set = static_cast<int>((l * rs * bytes_per_row / 64) % 64);
      if (!(used[0] >> set & 1)) { used[0] |= uint64_t{1} << set; ++sets; }
    }
    if (sets > best_sets) { best = rs; best_sets = sets; }
  }
  return best;
}

// Blocks of W rows over the pool: block(b) for b < blocks, each exactly once; the caller
// takes blocks too and returns when all are done. Helpers take blocks while they last; a
// helper that starts late finds none (the shared state outlives this call), so the
// caller never waits on a task that has not started.
//
// Blocks are taken ``chunk`` at a time (consecutive b): with short rows a block is a few
// hundred bytes of output, and a shared counter's cache line passed between the cores
// for every block cost more than the block (k = 7: 8192 blocks of 16 rows).
template <typename Block>
void run_blocks(ffi::ThreadPool& pool, int64_t blocks, Block block, int64_t chunk = 1) {
  struct Shared {
    alignas(64) std::atomic<int64_t> next{0};
    alignas(64) std::atomic<int64_t> done{0};
  };
  auto sh = std::make_shared<Shared>();
  chunk = std::max<int64_t>(1, chunk);
  auto work = [sh, blocks, block, chunk]() {
    for (int64_t b0; (b0 = sh->next.fetch_add(chunk)) < blocks;) {
      const int64_t b1 = std::min(blocks, b0 + chunk);
      for (int64_t b = b0; b < b1; ++b) block(b);
      sh->done.fetch_add(b1 - b0, std::memory_order_release);
    }
  };
  const int64_t grabs = (blocks + chunk - 1) / chunk;
  int64_t helpers = std::min<int64_t>(pool.num_threads(), grabs - 1);
  for (int64_t t = 0; t < helpers; ++t) pool.Schedule([work]() { work(); });
  work();
  while (sh->done.load(std::memory_order_acquire) < blocks) std::this_thread::yield();
}

// samples a grab of blocks should hold at least (run_blocks' chunk): about 16 KB of float32
constexpr int64_t kChunkSamples = 4096;

template <template <typename, int> class M, typename T>
void run_rows(ffi::ThreadPool& pool, const S<T>* const* params, S<T>* out, int64_t rows, int64_t n) {
  constexpr int W = G * 64 / sizeof(T);
  constexpr int P = M<T, W>::Params;
  // blocks: groups of W rows rs apart, in super-blocks of W rs rows; the rows past the
  // last super-block in contiguous blocks, the last one partial
  // rows no longer than a tile are written contiguously (run_short), a block's rows
  // one run of memory: there rs = 1
  const int64_t rs = n <= W ? 1 : row_step(rows, n * static_cast<int64_t>(sizeof(S<T>)), W);
  const int64_t strided = rows / (W * rs) * rs;          // blocks in super-blocks
  const int64_t tail0 = strided * W;                    // first row past them
  const int64_t blocks = strided + (rows - tail0 + W - 1) / W;
  std::array<const S<T>*, P> p;
  for (int i = 0; i < P; ++i) p[i] = params[i];
  run_blocks(pool, blocks, [p, out, rows, n, rs, strided, tail0](int64_t b) {
    if (b < strided)
      run_block<M, T>(p.data(), out, n, b / rs * W * rs + b % rs, rs, W);
    else {
      int64_t r0 = tail0 + (b - strided) * W;
      run_block<M, T>(p.data(), out, n, r0, 1, static_cast<int>(std::min<int64_t>(W, rows - r0)));
    }
  }, std::max<int64_t>(1, rs * (kChunkSamples / (W * rs * n))));
}

// -- demoivre-blocked: two short recurrences, then one product a pixel ------------------

// blocked.py: P_j = Z^j (j <= B) by P_j = P_(j-1) Z, W_m = Z^(mB) by W_m = W_(m-1) P_B;
// Z_(mB+j) = W_m P_j and I = wa Re(Z_(mB+j)) + wt Im(Z_(mB+j)), term for term, with the
// first product of each sum fused except in Im(W_m P_j) = Re W Im P + Im W Re P, where
// XLA fuses the second for weights of shape (C, S) with C S > 1 (for (S,) and (1, 1)
// it fuses others; accuracy/native/__init__.py). The recurrences run in the lanes of L
// rows at once; the products then go row by row, B samples a vector, so each row is
// written as one contiguous stream (no transposes, no cache-set conflicts between rows).
struct Blocked {
  static constexpr int Params = 4;
  static constexpr int B = 16;        // blocked.BLOCK

  template <typename T>
  static void run_block(const S<T>* const* p, S<T>* out, int64_t n, int64_t r0, int lanes) {
    constexpr int L = 64 / sizeof(T);
    const int b = static_cast<int>(std::min<int64_t>(n, B));   // blocked.block_size
    const int64_t m_all = (n + b - 1) / b;
    static thread_local std::vector<T> buf;
    buf.resize(static_cast<size_t>(2 * (B + 1 + m_all) * L));
    T* pr = buf.data();                 // P_j, j = 0..b: pr[j L + l]
    T* pi = pr + (B + 1) * L;
    T* ar = pi + (B + 1) * L;           // W_m, m < m_all
    T* ai = ar + m_all * L;
    alignas(64) T c[L], s[L], wa[L], wt[L];
    LANES(T, L, {
      int64_t r = r0 + (l < lanes ? l : 0);
      wa[l] = ld<T>(p[0], r); wt[l] = ld<T>(p[1], r); c[l] = ld<T>(p[2], r); s[l] = ld<T>(p[3], r);
      pr[l] = 1; pi[l] = 0; ar[l] = 1; ai[l] = 0;
    });
    for (int j = 1; j <= b; ++j)        // power: zr c - zi s, zr s + zi c
      LANES(T, L, {
        T zr = pr[(j - 1) * L + l], zi = pi[(j - 1) * L + l];
        pr[j * L + l] = fma_(zr, c[l], -(zi * s[l]));
        pi[j * L + l] = fma_(zr, s[l], zi * c[l]);
      });
    const T* br = pr + b * L;
    const T* bi = pi + b * L;
    for (int64_t m = 1; m < m_all; ++m) // anchor: wr br - wi bi, wr bi + wi br
      LANES(T, L, {
        T wr = ar[(m - 1) * L + l], wi = ai[(m - 1) * L + l];
        ar[m * L + l] = fma_(wr, br[l], -(wi * bi[l]));
        ai[m * L + l] = fma_(wr, bi[l], wi * br[l]);
      });
    for (int l = 0; l < lanes; ++l) {
      alignas(64) T qr[B], qi[B];
      for (int j = 0; j < b; ++j) { qr[j] = pr[j * L + l]; qi[j] = pi[j * L + l]; }
      const T u = wa[l], v = wt[l];
      S<T>* y = out + (r0 + l) * n;
      // I(mB + j) from W_m = x + i w and P_j
      auto pixel = [&](T x, T w, int j) __attribute__((always_inline)) {
        T zr = fma_(x, qr[j], -(w * qi[j]));
        T zi = fma_(w, qr[j], x * qi[j]);
        return Storage<T>::store(fma_(u, zr, v * zi));
      };
      int64_t m = 0;
      if (b == B) {
        for (; (m + 1) * B <= n; ++m) {  // whole blocks: B samples, one vector (float32)
          const T x = ar[m * L + l], w = ai[m * L + l];
          S<T>* ym = y + m * B;
          for (int j = 0; j < B; ++j) ym[j] = pixel(x, w, j);
        }
      }
      for (; m < m_all; ++m) {          // the last, partial block
        const T x = ar[m * L + l], w = ai[m * L + l];
        for (int j = 0; j < b && m * b + j < n; ++j) y[m * b + j] = pixel(x, w, j);
      }
    }
  }

  template <typename T>
  static void run(ffi::ThreadPool& pool, const S<T>* const* params, S<T>* out, int64_t rows, int64_t n) {
    constexpr int L = 64 / sizeof(T);
    std::array<const S<T>*, Params> p;
    for (int i = 0; i < Params; ++i) p[i] = params[i];
    run_blocks(pool, (rows + L - 1) / L, [p, out, rows, n](int64_t blk) {
      const int64_t r0 = blk * L;
      run_block<T>(p.data(), out, n, r0, static_cast<int>(std::min<int64_t>(L, rows - r0)));
    }, kChunkSamples / (L * n));
  }
};

// the step-by-step methods, as kernels
template <template <typename, int> class M> struct Recurrence {
  static constexpr int Params = M<float, 16>::Params;
  template <typename T>
  static void run(ffi::ThreadPool& pool, const S<T>* const* params, S<T>* out, int64_t rows, int64_t n) {
    run_rows<M, T>(pool, params, out, rows, n);
  }
};

template <class K>
ffi::Error call(ffi::ThreadPool pool, ffi::RemainingArgs args, ffi::Result<ffi::AnyBuffer> out) {
  constexpr int P = K::Params;
  if (args.size() != P) return ffi::Error::InvalidArgument("wrong number of parameters");
  // the output is (..., n) and every parameter has its leading shape (any rank: under
  // vmap, JAX adds batch axes to all of them)
  auto dims = out->dimensions();
  if (dims.size() < 1 || dims.back() < 1) return ffi::Error::InvalidArgument("output must be (..., samples)");
  const int64_t n = dims.back();
  const int64_t rows = static_cast<int64_t>(out->element_count()) / n;
  const auto type = out->element_type();
  const void* p[P];
  for (int i = 0; i < P; ++i) {
    auto a = args.get<ffi::AnyBuffer>(i);
    if (!a.has_value()) return ffi::Error::InvalidArgument("parameters must be arrays");
    if (a->element_type() != type || a->element_count() != static_cast<size_t>(rows))
      return ffi::Error::InvalidArgument("parameters must have the output's leading shape and dtype");
    p[i] = a->untyped_data();
  }
  if (type == ffi::F32)
    K::template run<float>(pool, reinterpret_cast<const float* const*>(p), out->typed_data<float>(), rows, n);
  else if (type == ffi::F64)
    K::template run<double>(pool, reinterpret_cast<const double* const*>(p), out->typed_data<double>(), rows, n);
#if ACCURACY_F16
  else if (type == ffi::F16)
    K::template run<_Float16>(pool, reinterpret_cast<const _Float16* const*>(p),
                              reinterpret_cast<_Float16*>(out->untyped_data()), rows, n);
#endif
  else if (type == ffi::BF16)
    K::template run<BF>(pool, reinterpret_cast<const uint16_t* const*>(p),
                    reinterpret_cast<uint16_t*>(out->untyped_data()), rows, n);
  else
    return ffi::Error::InvalidArgument("float32, float64, bfloat16 or (with AVX512-FP16) float16 only");
  return ffi::Error::Success();
}

}  // namespace

#define ACCURACY_HANDLER(NAME, K)                                                           \
  XLA_FFI_DEFINE_HANDLER_SYMBOL(NAME, call<K>,                                             \
      ffi::Ffi::Bind().Ctx<ffi::ThreadPool>().RemainingArgs().Ret<ffi::AnyBuffer>())

ACCURACY_HANDLER(accuracy_demoivre, Recurrence<DeMoivre>);
ACCURACY_HANDLER(accuracy_singleton, Recurrence<Singleton>);
ACCURACY_HANDLER(accuracy_chebyshev, Recurrence<Chebyshev>);
ACCURACY_HANDLER(accuracy_reinsch, Recurrence<Reinsch>);
ACCURACY_HANDLER(accuracy_prefix, Recurrence<Prefix>);
ACCURACY_HANDLER(accuracy_blocked, Blocked);

// whether the float16 kernels were built (the CPU computes float16 natively)
extern "C" int accuracy_has_float16() { return ACCURACY_F16; }
