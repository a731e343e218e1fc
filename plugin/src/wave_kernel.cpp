#include "wave_kernel.hpp"

#include <immintrin.h>

#include <stdexcept>
#include <string>

#include "limbwave/wave.hpp"

namespace limbwave {
namespace {

// ---- portable: one cell at a time -------------------------------------------------------------
template <bool kIso, int kZ>
RowScan step_portable(const float* __restrict u, float* __restrict un, const float* __restrict cs,
                      float* __restrict b, size_t base, uint64_t mask, long sy, const long* szs, const KernelParams& p,
                      uint8_t* lanes) {
  [[maybe_unused]] const long sz = kZ > 0 ? szs[0] : 0, sz2 = kZ > 1 ? szs[1] : 0, sz3 = kZ > 2 ? szs[2] : 0;
  [[maybe_unused]] const float wz2 = p.wz2, wz3 = p.wz3;
  const float h = p.h, d0 = p.d0, wa = p.wa, wd = p.wd, wz = p.wz, snap = p.snap, flo = p.front_lo,
              fhi = p.front_hi, th = p.u_th, tau_prev = p.tau_prev;
  constexpr float kInf = __builtin_inff();
  RowScan out;
  while (mask) {
    const int t = __builtin_ctzll(mask);
    mask &= mask - 1;
    ++out.tiles;
    const size_t b0 = base + static_cast<size_t>(t) * kTile;
    int changed = 0, front = 0;
    for (int n = 0; n < kTile; ++n) {
      const size_t i = b0 + n;
      const float ui = u[i];
      float lap = wa * (u[i + 1] + u[i - 1] + u[i + sy] + u[i - sy]);
      if constexpr (kIso) lap += wd * (u[i + 1 + sy] + u[i + 1 - sy] + u[i - 1 + sy] + u[i - 1 - sy]);
      if constexpr (kZ > 0) lap += wz * (u[i + sz] + u[i - sz]);
      if constexpr (kZ > 1) lap += wz2 * (u[i + sz2] + u[i - sz2]);
      if constexpr (kZ > 2) lap += wz3 * (u[i + sz3] + u[i - sz3]);
      lap -= cs[i] * ui;
      const float v = cs[i] < 0.f ? ui : ui + h * (wave_f(ui) + d0 * lap);
      const float c = v < snap ? 0.f : (v > 1.f - snap ? 1.f : v);
      un[i] = c;
      changed |= static_cast<int>(c != ui) << n;
      front |= static_cast<int>((c >= flo) & (c <= fhi)) << n;
      if (c >= th && ui < th && b[i] == kInf) {
        b[i] = tau_prev + h * (th - ui) / (c - ui);
        ++out.reached;
      }
    }
    lanes[t] = static_cast<uint8_t>(front);
    out.changed |= static_cast<uint64_t>(changed != 0) << t;
    out.edge_lo |= static_cast<uint64_t>(changed & 1) << t;
    out.edge_hi |= static_cast<uint64_t>((changed >> (kTile - 1)) & 1) << t;
    out.front |= static_cast<uint64_t>(front != 0) << t;
  }
  return out;
}

// ---- AVX2: one tile (8 cells) per iteration, the same operations lane by lane -----------------
template <bool kIso, int kZ>
__attribute__((target("avx2,popcnt"))) RowScan step_avx2(const float* u, float* un, const float* cs, float* b, size_t base,
                                                  uint64_t mask, long sy, const long* szs, const KernelParams& p,
                                                  uint8_t* lanes) {
  [[maybe_unused]] const long sz = kZ > 0 ? szs[0] : 0, sz2 = kZ > 1 ? szs[1] : 0, sz3 = kZ > 2 ? szs[2] : 0;
  [[maybe_unused]] const __m256 wz2 = _mm256_set1_ps(p.wz2), wz3 = _mm256_set1_ps(p.wz3);
  const __m256 h = _mm256_set1_ps(p.h), d0 = _mm256_set1_ps(p.d0), wa = _mm256_set1_ps(p.wa),
               wd = _mm256_set1_ps(p.wd), wz = _mm256_set1_ps(p.wz), snap = _mm256_set1_ps(p.snap),
               snap_hi = _mm256_set1_ps(1.f - p.snap), flo = _mm256_set1_ps(p.front_lo),
               fhi = _mm256_set1_ps(p.front_hi), tenth = _mm256_set1_ps(0.1f), one = _mm256_set1_ps(1.f),
               zero = _mm256_setzero_ps(), th = _mm256_set1_ps(p.u_th), tau_prev = _mm256_set1_ps(p.tau_prev),
               inf = _mm256_set1_ps(__builtin_inff());
  RowScan out;
  const uint64_t stepped = mask;
  out.tiles = __builtin_popcountll(mask);
  // Per tile, its changed-lane byte here and its front-lane byte in `lanes`; the tile bit masks
  // are made from both with four vector compares after the loop (bytes of tiles not in the mask
  // are stale and masked off).
  alignas(32) uint8_t chgb[64] = {};
  while (mask) {
    const int t = __builtin_ctzll(mask);
    mask &= mask - 1;
    const float* c0 = u + base + static_cast<size_t>(t) * kTile;
    const __m256 ui = _mm256_loadu_ps(c0);
    // Left to right, exactly as the portable expression associates.
    __m256 s = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_loadu_ps(c0 + 1), _mm256_loadu_ps(c0 - 1)),
                                           _mm256_loadu_ps(c0 + sy)),
                             _mm256_loadu_ps(c0 - sy));
    __m256 lap = _mm256_mul_ps(wa, s);
    if constexpr (kIso) {
      s = _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_loadu_ps(c0 + 1 + sy), _mm256_loadu_ps(c0 + 1 - sy)),
                                      _mm256_loadu_ps(c0 - 1 + sy)),
                        _mm256_loadu_ps(c0 - 1 - sy));
      lap = _mm256_add_ps(lap, _mm256_mul_ps(wd, s));
    }
    if constexpr (kZ > 0) lap = _mm256_add_ps(lap, _mm256_mul_ps(wz, _mm256_add_ps(_mm256_loadu_ps(c0 + sz), _mm256_loadu_ps(c0 - sz))));
    if constexpr (kZ > 1) lap = _mm256_add_ps(lap, _mm256_mul_ps(wz2, _mm256_add_ps(_mm256_loadu_ps(c0 + sz2), _mm256_loadu_ps(c0 - sz2))));
    if constexpr (kZ > 2) lap = _mm256_add_ps(lap, _mm256_mul_ps(wz3, _mm256_add_ps(_mm256_loadu_ps(c0 + sz3), _mm256_loadu_ps(c0 - sz3))));
    const __m256 w = _mm256_loadu_ps(cs + (c0 - u));
    lap = _mm256_sub_ps(lap, _mm256_mul_ps(w, ui));
    const __m256 f = _mm256_mul_ps(_mm256_mul_ps(ui, _mm256_sub_ps(ui, tenth)), _mm256_sub_ps(one, ui));
    const __m256 upd = _mm256_add_ps(ui, _mm256_mul_ps(h, _mm256_add_ps(f, _mm256_mul_ps(d0, lap))));
    const __m256 v = _mm256_blendv_ps(upd, ui, _mm256_cmp_ps(w, zero, _CMP_LT_OQ));
    __m256 c = _mm256_blendv_ps(v, one, _mm256_cmp_ps(v, snap_hi, _CMP_GT_OQ));
    c = _mm256_blendv_ps(c, zero, _mm256_cmp_ps(v, snap, _CMP_LT_OQ));
    _mm256_storeu_ps(un + (c0 - u), c);
    const int chg = _mm256_movemask_ps(_mm256_cmp_ps(c, ui, _CMP_NEQ_OQ));
    const int fr = _mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(c, flo, _CMP_GE_OQ), _mm256_cmp_ps(c, fhi, _CMP_LE_OQ)));
    const __m256 cross = _mm256_and_ps(_mm256_cmp_ps(c, th, _CMP_GE_OQ), _mm256_cmp_ps(ui, th, _CMP_LT_OQ));
    if (_mm256_movemask_ps(cross)) {  // rare: a few percent of the tiles
      float* bt = b + (c0 - u);
      const __m256 bo = _mm256_loadu_ps(bt);
      const __m256 take = _mm256_and_ps(cross, _mm256_cmp_ps(bo, inf, _CMP_EQ_OQ));
      // The portable expression's order: τ_prev + ((h·(u_th − u)) / (c − u)).
      const __m256 bn = _mm256_add_ps(tau_prev, _mm256_div_ps(_mm256_mul_ps(h, _mm256_sub_ps(th, ui)), _mm256_sub_ps(c, ui)));
      _mm256_storeu_ps(bt, _mm256_blendv_ps(bo, bn, take));
      out.reached += __builtin_popcount(static_cast<unsigned>(_mm256_movemask_ps(take)));
    }
    chgb[t] = static_cast<uint8_t>(chg);
    lanes[t] = static_cast<uint8_t>(fr);
  }
  // (Written out: lambdas would not inherit the avx2 target.)
  const __m256i z = _mm256_setzero_si256();
  const __m256i c_lo = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(chgb)),
                c_hi = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(chgb + 32)),
                f_lo = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(lanes)),
                f_hi = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(lanes + 32));
#define LW_BITS(lo32, hi32) (static_cast<uint64_t>(static_cast<uint32_t>(lo32)) | static_cast<uint64_t>(static_cast<uint32_t>(hi32)) << 32)
  // A byte that is not zero: the tile changed / has a front cell; its top bit is lane 7, and
  // shifting each 16-bit pair left by 7 brings lane 0 of both bytes to their top bits.
  out.changed = LW_BITS(~_mm256_movemask_epi8(_mm256_cmpeq_epi8(c_lo, z)), ~_mm256_movemask_epi8(_mm256_cmpeq_epi8(c_hi, z))) & stepped;
  out.edge_hi = LW_BITS(_mm256_movemask_epi8(c_lo), _mm256_movemask_epi8(c_hi)) & stepped;
  out.edge_lo = LW_BITS(_mm256_movemask_epi8(_mm256_slli_epi16(c_lo, 7)), _mm256_movemask_epi8(_mm256_slli_epi16(c_hi, 7))) & stepped;
  out.front = LW_BITS(~_mm256_movemask_epi8(_mm256_cmpeq_epi8(f_lo, z)), ~_mm256_movemask_epi8(_mm256_cmpeq_epi8(f_hi, z))) & stepped;
#undef LW_BITS
  return out;
}

}  // namespace

bool wave_kernel_available(WaveKernel k) {
  switch (k) {
    case WaveKernel::best:
    case WaveKernel::portable: return true;
    case WaveKernel::avx2: return __builtin_cpu_supports("avx2");
  }
  return false;
}

WaveKernel wave_kernel_chosen(WaveKernel k) {
  if (k == WaveKernel::best)
    return wave_kernel_available(WaveKernel::avx2) ? WaveKernel::avx2 : WaveKernel::portable;
  if (!wave_kernel_available(k))
    throw std::invalid_argument(std::string("this CPU cannot run the ") + wave_kernel_name(k) + " wave kernel");
  return k;
}

const char* wave_kernel_name(WaveKernel k) {
  switch (k) {
    case WaveKernel::best: return "best";
    case WaveKernel::avx2: return "avx2";
    case WaveKernel::portable: return "portable";
  }
  return "?";
}

namespace {

template <bool kIso, int kZ>
StepFn pick(bool avx2) {
  return avx2 ? step_avx2<kIso, kZ> : step_portable<kIso, kZ>;
}

template <bool kIso>
StepFn pick_axes(int axes, bool avx2) {
  switch (axes) {
    case 0: return pick<kIso, 0>(avx2);
    case 1: return pick<kIso, 1>(avx2);
    case 2: return pick<kIso, 2>(avx2);
    case 3: return pick<kIso, 3>(avx2);
  }
  throw std::invalid_argument("the wave kernel has 0 to 3 distal axes, got " + std::to_string(axes));
}

}  // namespace

StepFn wave_step_fn(bool isotropic, int distal_axes, WaveKernel kernel) {
  const bool avx2 = wave_kernel_chosen(kernel) == WaveKernel::avx2;
  return isotropic ? pick_axes<true>(distal_axes, avx2) : pick_axes<false>(distal_axes, avx2);
}

}  // namespace limbwave
