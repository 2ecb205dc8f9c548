// Highway's dynamic dispatch compiles this file once per target: foreach_target.h includes it again
// for each, with HWY_NAMESPACE naming the target; the HWY_ONCE part is compiled once.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "uv_lookup_kernel.cpp"
#include <hwy/foreach_target.h>  // must precede highway.h
#include <hwy/highway.h>

#include <limits>

#include "geometry/reflection.h"
#include "geometry/vector_util.h"
#include "uv_lookup_kernel.h"

HWY_BEFORE_NAMESPACE();
namespace envmap::uv_detail::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The largest vector this build may use (AVX-512 / SVE 2048 bits: 64 floats).
constexpr size_t kMaxLanes = 64;

// v / |v| by safe_normalize's fast path, with the lanes where that path applies.
template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Mask<D> normalize(D d, V& x, V& y, V& z) {
  const V len2 = hn::Add(hn::Add(hn::Mul(x, x), hn::Mul(y, y)), hn::Mul(z, z));
  const auto fast = hn::And(hn::Gt(len2, hn::Set(d, std::numeric_limits<float>::min() * 16.0f)),
                            hn::Lt(len2, hn::Set(d, std::numeric_limits<float>::max() / 16.0f)));
  const V inv = hn::Div(hn::Set(d, 1.0f), hn::Sqrt(len2));
  x = hn::Mul(x, inv);
  y = hn::Mul(y, inv);
  z = hn::Mul(z, inv);
  return fast;
}

template <class D, class V = hn::Vec<D>>
HWY_INLINE V clamp01(D d, V x) {
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  return hn::IfThenElse(hn::Lt(x, zero), zero, hn::IfThenElse(hn::Gt(x, one), one, x));
}

template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Mask<D> all_finite(D d, V x, V y, V z) {
  const V inf = hn::Set(d, std::numeric_limits<float>::infinity());
  // |v| < inf is false for infinities and NaN alike.
  return hn::And(hn::And(hn::Lt(hn::Abs(x), inf), hn::Lt(hn::Abs(y), inf)), hn::Lt(hn::Abs(z), inf));
}

LookupFailure LookupVertices(const LookupPass& pass, size_t begin, size_t end, uint32_t& next) {
  if (pass.box) return lookup_vertices_scalar(pass, begin, end, next);
  const hn::ScalableTag<float> d;
  using V = hn::Vec<decltype(d)>;
  const size_t lanes = hn::Lanes(d);
  HWY_ALIGN float ux[kMaxLanes], uy[kMaxLanes], uz[kMaxLanes], face[kMaxLanes], s[kMaxLanes], t[kMaxLanes],
      q[kMaxLanes], fast[kMaxLanes], wx[kMaxLanes], wy[kMaxLanes], wz[kMaxLanes];
  const V ex = hn::Set(d, pass.eye.x), ey = hn::Set(d, pass.eye.y), ez = hn::Set(d, pass.eye.z);
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0f), half = hn::Set(d, 0.5f), two = hn::Set(d, 2.0f);
  const glm::mat3* m = pass.normal_matrix;
  size_t v = begin;
  for (; v + lanes <= end; v += lanes) {
    bool any = false;
    for (size_t i = 0; i < lanes; ++i) any |= pass.used[v + i] != 0;
    V px, py, pz;
    const bool check_positions = !pass.prevalidated;
    if (any || check_positions) hn::LoadInterleaved3(d, &pass.positions[v].x, px, py, pz);
    // A non-finite position anywhere in the block: the scalar path finds the first failure in order.
    if (check_positions && !hn::AllTrue(d, all_finite(d, px, py, pz))) {
      if (const LookupFailure f = lookup_vertices_scalar(pass, v, v + lanes, next); f.vertex != kNoElement) return f;
      continue;
    }
    if (!any) continue;
    V nx, ny, nz;
    hn::LoadInterleaved3(d, &pass.normals[v].x, nx, ny, nz);
    auto ok = hn::Eq(zero, zero);  // lanes this path computes as the scalar one does
    if (!pass.prevalidated) {
      ok = all_finite(d, nx, ny, nz);
      if (m) {  // glm's mat3 * vec3: row by row, ((m0 x + m1 y) + m2 z)
        const glm::mat3& c = *m;
        const V tx = hn::Add(hn::Add(hn::Mul(hn::Set(d, c[0][0]), nx), hn::Mul(hn::Set(d, c[1][0]), ny)),
                             hn::Mul(hn::Set(d, c[2][0]), nz));
        const V ty = hn::Add(hn::Add(hn::Mul(hn::Set(d, c[0][1]), nx), hn::Mul(hn::Set(d, c[1][1]), ny)),
                             hn::Mul(hn::Set(d, c[2][1]), nz));
        const V tz = hn::Add(hn::Add(hn::Mul(hn::Set(d, c[0][2]), nx), hn::Mul(hn::Set(d, c[1][2]), ny)),
                             hn::Mul(hn::Set(d, c[2][2]), nz));
        nx = tx;
        ny = ty;
        nz = tz;
      }
      ok = hn::And(ok, normalize(d, nx, ny, nz));
    }
    if (pass.renormalize) ok = hn::And(ok, normalize(d, nx, ny, nz));
    // lookup_direction: l = normalise(eye - x), r = 2 (n.l) n - l, normalised.
    V lx = hn::Sub(ex, px), ly = hn::Sub(ey, py), lz = hn::Sub(ez, pz);
    ok = hn::And(ok, normalize(d, lx, ly, lz));
    const V k = hn::Mul(two, hn::Add(hn::Add(hn::Mul(nx, lx), hn::Mul(ny, ly)), hn::Mul(nz, lz)));
    V rx = hn::Sub(hn::Mul(k, nx), lx), ry = hn::Sub(hn::Mul(k, ny), ly), rz = hn::Sub(hn::Mul(k, nz), lz);
    ok = hn::And(ok, normalize(d, rx, ry, rz));
    // select_face: x over y over z, then the sign.
    const V ax = hn::Abs(rx), ay = hn::Abs(ry), az = hn::Abs(rz);
    const auto is_x = hn::And(hn::Ge(ax, ay), hn::Ge(ax, az));
    const auto is_y = hn::AndNot(is_x, hn::Ge(ay, az));
    const V f =
        hn::IfThenElse(is_x, hn::IfThenElse(hn::Ge(rx, zero), hn::Set(d, 0.0f), hn::Set(d, 1.0f)),
                       hn::IfThenElse(is_y, hn::IfThenElse(hn::Ge(ry, zero), hn::Set(d, 2.0f), hn::Set(d, 3.0f)),
                                      hn::IfThenElse(hn::Ge(rz, zero), hn::Set(d, 4.0f), hn::Set(d, 5.0f))));
    // face_sc_tc_ma's table: sc, tc and |ma| of the lane's face.
    const auto neg_x = hn::Lt(rx, zero), neg_z = hn::Lt(rz, zero);
    const V sc = hn::IfThenElse(is_x, hn::IfThenElse(neg_x, rz, hn::Neg(rz)),
                                hn::IfThenElse(is_y, rx, hn::IfThenElse(neg_z, hn::Neg(rx), rx)));
    const V tc = hn::IfThenElse(is_y, hn::IfThenElse(hn::Ge(ry, zero), rz, hn::Neg(rz)), hn::Neg(ry));
    const V ma = hn::IfThenElse(is_x, ax, hn::IfThenElse(is_y, ay, az));
    const V inv = hn::Div(one, ma);
    const V sv = clamp01(d, hn::Mul(hn::Add(hn::Mul(sc, inv), one), half));
    const V tv = clamp01(d, hn::Mul(hn::Add(hn::Mul(tc, inv), one), half));
    hn::Store(rx, d, ux);
    hn::Store(ry, d, uy);
    hn::Store(rz, d, uz);
    hn::Store(f, d, face);
    hn::Store(sv, d, s);
    hn::Store(tv, d, t);
    hn::Store(ma, d, q);
    hn::Store(nx, d, wx);
    hn::Store(ny, d, wy);
    hn::Store(nz, d, wz);
    hn::Store(hn::IfThenElseZero(ok, one), d, fast);
    for (size_t i = 0; i < lanes; ++i) {
      const size_t vi = v + i;
      if (!pass.used[vi]) continue;
      if (fast[i] == 0.0f) {
        // Outside the fast path's range, or an input the checks refuse: the scalar path, which
        // knows safe_normalize's slow path and names the failure.
        if (const LookupFailure fail = lookup_vertices_scalar(pass, vi, vi + 1, next); fail.vertex != kNoElement)
          return fail;
        continue;
      }
      record_vertex(pass, vi, glm::vec3(ux[i], uy[i], uz[i]), static_cast<CubeFace>(static_cast<uint8_t>(face[i])),
                    glm::vec3(wx[i], wy[i], wz[i]), glm::vec2(s[i], t[i]), q[i], next);
    }
  }
  return lookup_vertices_scalar(pass, v, end, next);
}

const char* Target() { return hwy::TargetName(HWY_TARGET); }

}  // namespace envmap::uv_detail::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace envmap::uv_detail {

HWY_EXPORT(LookupVertices);
HWY_EXPORT(Target);

LookupFailure lookup_vertices(const LookupPass& pass, size_t begin, size_t end, uint32_t& next) {
  return HWY_DYNAMIC_DISPATCH(LookupVertices)(pass, begin, end, next);
}

const char* lookup_simd_target() { return HWY_DYNAMIC_DISPATCH(Target)(); }

LookupFailure lookup_vertices_scalar(const LookupPass& pass, size_t begin, size_t end, uint32_t& next) {
  for (size_t v = begin; v < end; ++v) {
    const glm::vec3& x = pass.positions[v];
    if (!pass.prevalidated && !finite(x)) return {v, "position is not finite (after the object transform)"};
    if (!pass.used[v]) continue;
    glm::vec3 n = pass.normals[v];
    if (!pass.prevalidated) {
      const glm::vec3 n_obj = n;
      if (!finite(n_obj)) return {v, "normal is not finite"};
      if (!safe_normalize(pass.normal_matrix ? *pass.normal_matrix * n_obj : n_obj, n)) return {v, "normal is zero"};
    }
    if (pass.renormalize) safe_normalize(glm::vec3(n), n);  // a unit vector: always succeeds
    glm::vec3 unit;
    if (!lookup_direction(x, n, pass.eye, pass.box, unit))
      return {v, "the eye coincides with the vertex; its reflection is undefined"};
    const CubeFace f = select_face(unit);
    record_vertex(pass, v, unit, f, n, face_st(f, unit), face_major(f, unit), next);
  }
  return {};
}

}  // namespace envmap::uv_detail
#endif
