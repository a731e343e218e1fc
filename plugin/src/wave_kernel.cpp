#include "wave_kernel.hpp"

#include "limbwave/wave.hpp"

namespace limbwave {
namespace {

template <bool kIso, bool kH3>
inline __attribute__((always_inline)) RowScan step_body(const float* __restrict u, float* __restrict un,
                                                        const float* __restrict cs, const float* __restrict q,
                                                        size_t base, uint64_t mask, long sy, long sz,
                                                        const KernelParams& p) {
  const float h = p.h, d0 = p.d0, wa = p.wa, wd = p.wd, wz = p.wz, snap = p.snap, flo = p.front_lo,
              fhi = p.front_hi, th = p.u_th;
  RowScan out;
  while (mask) {
    const int t = __builtin_ctzll(mask);
    mask &= mask - 1;
    const size_t b0 = base + static_cast<size_t>(t) * kTile;
    int changed = 0, attention = 0, tr = 0;
    for (int n = 0; n < kTile; ++n) {  // a fixed trip count: one 8-lane vector
      const size_t i = b0 + n;
      const float ui = u[i];
      float lap = wa * (u[i + 1] + u[i - 1] + u[i + sy] + u[i - sy]);
      if constexpr (kIso) lap += wd * (u[i + 1 + sy] + u[i + 1 - sy] + u[i - 1 + sy] + u[i - 1 - sy]);
      if constexpr (kH3) lap += wz * (u[i + sz] + u[i - sz]);
      lap -= cs[i] * ui;
      const float v = ui + q[i] * (h * (wave_f(ui) + d0 * lap));
      const float c = v < snap ? 0.f : (v > 1.f - snap ? 1.f : v);
      un[i] = c;
      changed |= c != ui;
      attention |= ((c >= flo) & (c <= fhi)) | ((ui < th) & (c >= th));
      tr += static_cast<int>((c > 0.02f) & (c < 0.98f)) - static_cast<int>((ui > 0.02f) & (ui < 0.98f));
    }
    out.changed |= static_cast<uint64_t>(changed != 0) << t;
    out.attention |= static_cast<uint64_t>(attention != 0) << t;
    out.transition += tr;
  }
  return out;
}

#define LIMBWAVE_STEP_FN(name, iso, h3)                                                                        \
  __attribute__((target_clones("avx2", "default"))) RowScan name(const float* u, float* un, const float* cs, \
                                                                  const float* q, size_t base, uint64_t mask, \
                                                                  long sy, long sz, const KernelParams& p) {  \
    return step_body<iso, h3>(u, un, cs, q, base, mask, sy, sz, p);                                          \
  }
LIMBWAVE_STEP_FN(step_iso_h3, true, true)
LIMBWAVE_STEP_FN(step_iso_h2, true, false)
LIMBWAVE_STEP_FN(step_cmp_h3, false, true)
LIMBWAVE_STEP_FN(step_cmp_h2, false, false)
#undef LIMBWAVE_STEP_FN

}  // namespace

StepFn wave_step_fn(bool isotropic, bool h3) {
  if (isotropic) return h3 ? step_iso_h3 : step_iso_h2;
  return h3 ? step_cmp_h3 : step_cmp_h2;
}

}  // namespace limbwave
