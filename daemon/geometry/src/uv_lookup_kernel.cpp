// Highway's dynamic dispatch compiles this file once per target: foreach_target.h includes it again
// for each, with HWY_NAMESPACE naming the target; the HWY_ONCE part is compiled once.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "uv_lookup_kernel.cpp"
#include <hwy/foreach_target.h>  // must precede highway.h
#include <hwy/highway.h>

#include <cstring>
#include <limits>

#include "geometry/reflection.h"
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

size_t LookupVertices(const LookupPass& pass, size_t begin, size_t end, uint32_t& next) {
  const hn::ScalableTag<float> d;
  using V = hn::Vec<decltype(d)>;
  const size_t lanes = hn::Lanes(d);
  HWY_ALIGN float ux[kMaxLanes], uy[kMaxLanes], uz[kMaxLanes], face[kMaxLanes], s[kMaxLanes], t[kMaxLanes],
      q[kMaxLanes], fast[kMaxLanes];
  const V ex = hn::Set(d, pass.eye.x), ey = hn::Set(d, pass.eye.y), ez = hn::Set(d, pass.eye.z);
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0f), half = hn::Set(d, 0.5f), two = hn::Set(d, 2.0f);
  size_t v = begin;
  for (; v + lanes <= end; v += lanes) {
    bool any = false;
    for (size_t i = 0; i < lanes; ++i) any |= pass.used[v + i] != 0;
    if (!any) continue;
    V px, py, pz, nx, ny, nz;
    hn::LoadInterleaved3(d, &pass.positions[v].x, px, py, pz);
    hn::LoadInterleaved3(d, &pass.unit_normals[v].x, nx, ny, nz);
    // lookup_direction: l = normalise(eye - x), r = 2 (n.l) n - l, normalised.
    V lx = hn::Sub(ex, px), ly = hn::Sub(ey, py), lz = hn::Sub(ez, pz);
    const auto fast_l = normalize(d, lx, ly, lz);
    const V k = hn::Mul(two, hn::Add(hn::Add(hn::Mul(nx, lx), hn::Mul(ny, ly)), hn::Mul(nz, lz)));
    V rx = hn::Sub(hn::Mul(k, nx), lx), ry = hn::Sub(hn::Mul(k, ny), ly), rz = hn::Sub(hn::Mul(k, nz), lz);
    const auto fast_r = normalize(d, rx, ry, rz);
    // select_face: x over y over z, then the sign.
    const V ax = hn::Abs(rx), ay = hn::Abs(ry), az = hn::Abs(rz);
    const auto is_x = hn::And(hn::Ge(ax, ay), hn::Ge(ax, az));
    const auto is_y = hn::AndNot(is_x, hn::Ge(ay, az));
    const auto is_z = hn::Not(hn::Or(is_x, is_y));
    const V f = hn::IfThenElse(is_x, hn::IfThenElse(hn::Ge(rx, zero), hn::Set(d, 0.0f), hn::Set(d, 1.0f)),
                               hn::IfThenElse(is_y, hn::IfThenElse(hn::Ge(ry, zero), hn::Set(d, 2.0f), hn::Set(d, 3.0f)),
                                              hn::IfThenElse(hn::Ge(rz, zero), hn::Set(d, 4.0f), hn::Set(d, 5.0f))));
    // face_sc_tc_ma's table: sc, tc and |ma| of the lane's face.
    const auto neg_x = hn::Lt(rx, zero), neg_y = hn::Lt(ry, zero), neg_z = hn::Lt(rz, zero);
    (void)neg_y;
    const V sc = hn::IfThenElse(is_x, hn::IfThenElse(neg_x, rz, hn::Neg(rz)),
                                hn::IfThenElse(is_y, rx, hn::IfThenElse(neg_z, hn::Neg(rx), rx)));
    const V tc = hn::IfThenElse(is_y, hn::IfThenElse(hn::Ge(ry, zero), rz, hn::Neg(rz)), hn::Neg(ry));
    const V ma = hn::IfThenElse(is_x, ax, hn::IfThenElse(is_y, ay, az));
    (void)is_z;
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
    hn::Store(hn::IfThenElseZero(hn::And(fast_l, fast_r), one), d, fast);
    for (size_t i = 0; i < lanes; ++i) {
      const size_t vi = v + i;
      if (!pass.used[vi]) continue;
      if (fast[i] == 0.0f) {
        // Out of the fast path's range: the scalar path, which knows the slow path and the failures.
        if (const size_t bad = lookup_vertices_scalar(pass, vi, vi + 1, next); bad != kNoElement) return bad;
        continue;
      }
      const CubeFace cf = static_cast<CubeFace>(static_cast<uint8_t>(face[i]));
      VertexLookup& l = pass.lookup[vi];
      l.unit = glm::vec3(ux[i], uy[i], uz[i]);
      l.output = next;
      l.face = cf;
      pass.uv_map->write(pass.vertices[next++], cf, pass.positions[vi], pass.unit_normals[vi], glm::vec2(s[i], t[i]), q[i]);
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

size_t lookup_vertices(const LookupPass& pass, size_t begin, size_t end, uint32_t& next) {
  return HWY_DYNAMIC_DISPATCH(LookupVertices)(pass, begin, end, next);
}

const char* lookup_simd_target() { return HWY_DYNAMIC_DISPATCH(Target)(); }

size_t lookup_vertices_scalar(const LookupPass& pass, size_t begin, size_t end, uint32_t& next) {
  for (size_t v = begin; v < end; ++v) {
    if (!pass.used[v]) continue;
    glm::vec3 unit;
    if (!lookup_direction(pass.positions[v], pass.unit_normals[v], pass.eye, nullptr, unit)) return v;
    const CubeFace f = select_face(unit);
    VertexLookup& l = pass.lookup[v];
    l.unit = unit;
    l.output = next;
    l.face = f;
    pass.uv_map->write(pass.vertices[next++], f, pass.positions[v], pass.unit_normals[v], unit);
  }
  return kNoElement;
}

}  // namespace envmap::uv_detail
#endif
