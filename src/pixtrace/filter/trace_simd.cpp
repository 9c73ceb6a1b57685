// The block tracer (trace_simd.h): Highway compiles this file once per x86 target (SSSE3
// to AVX-512) and picks the best one at run time. It must be compiled with
// -ffp-contract=off: a fused multiply-add would round once where traceSample rounds twice.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "pixtrace/filter/trace_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include "pixtrace/filter/relight.h"
#include "pixtrace/filter/trace.h"

HWY_BEFORE_NAMESPACE();
namespace pixtrace {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Each helper below is the lane-wise twin of one expression of traceSample, in its order.

// row . (p, 1): ((r0 px + r1 py) + r2 pz) + r3, as Mat4's row products and Vec4 rows.
template <class D, class V = hn::Vec<D>>
HWY_INLINE V affineRow(D d, const float* row, V px, V py, V pz) {
  V sum = hn::Add(hn::Mul(hn::Set(d, row[0]), px), hn::Mul(hn::Set(d, row[1]), py));
  return hn::Add(hn::Add(sum, hn::Mul(hn::Set(d, row[2]), pz)), hn::Set(d, row[3]));
}

// dot(a, b) of Vec3.
template <class V>
HWY_INLINE V dot3(V ax, V ay, V az, V bx, V by, V bz) {
  return hn::Add(hn::Add(hn::Mul(ax, bx), hn::Mul(ay, by)), hn::Mul(az, bz));
}

// trace.cpp's cube.
template <class V>
HWY_INLINE V cube(V x) {
  return hn::Mul(hn::Mul(x, x), x);
}

// A Vec3 per lane.
template <class D>
struct Lanes3 {
  hn::Vec<D> x, y, z;
};

// The lanes' Vec3s at indices 3 c, 3 c + 1, 3 c + 2 of a float array of Vec3 (c: lane's item).
template <class D, class VI>
HWY_INLINE Lanes3<D> gather3(D d, const float* base, VI item3) {
  const hn::RebindToSigned<D> di;
  return {hn::GatherIndex(d, base, item3), hn::GatherIndex(d, base, hn::Add(item3, hn::Set(di, 1))),
          hn::GatherIndex(d, base, hn::Add(item3, hn::Set(di, 2)))};
}

// The normals of faces 3 x face3 / 3: one load where every lane names one face (a large
// face covers most vectors, and a gather costs several loads' time).
template <class D, class VI>
HWY_INLINE Lanes3<D> faceNormals(D d, const float* normals, VI face3) {
  const hn::RebindToSigned<D> di;
  const int32_t first = hn::GetLane(face3);
  if (!hn::AllTrue(di, hn::Eq(face3, hn::Set(di, first)))) return gather3(d, normals, face3);
  return {hn::Set(d, normals[first]), hn::Set(d, normals[first + 1]), hn::Set(d, normals[first + 2])};
}

// dot(n, p - eye): which side of the face the eye sees.
template <class D>
HWY_INLINE hn::Vec<D> facing(D d, const Lanes3<D>& n, const Lanes3<D>& p, const std::array<float, 3>& eye) {
  return dot3(n.x, n.y, n.z, hn::Sub(p.x, hn::Set(d, eye[0])), hn::Sub(p.y, hn::Set(d, eye[1])),
              hn::Sub(p.z, hn::Set(d, eye[2])));
}

// The density correction dchi/dx, clamped: (f0/ft)^2 areaT0 / areaT, areaT0 =
// s^3 |n.(p - c)| / z^3 at t0 and areaT the frame's own (PrimaryHits, signedImageArea).
template <class D, class V = hn::Vec<D>>
HWY_INLINE V densityWeight(D d, const SimdTraceInput& in, const SimdRoute& route, V facingT0, V areaT, V inverseDepth) {
  const V areaT0 = hn::Mul(hn::Mul(cube(hn::Set(d, route.scaleT0)), hn::Abs(facingT0)), cube(inverseDepth));
  const V unit = hn::Set(d, 1.f);
  V density = hn::IfThenElse(hn::Gt(areaT, hn::Zero(d)), hn::Div(hn::Mul(hn::Set(d, in.focalRatio2), areaT0), areaT), unit);
  density = hn::IfThenElse(hn::IsFinite(density), density, unit);
  return hn::Min(hn::Max(density, hn::Set(d, kMinDensity)), hn::Set(d, kMaxDensity));
}

// hidingDepth's table index for raster (x, y): the 2x2 maximum at the four samples around
// it (Nearest4), or the 3x3 maximum at the landing pixel.
template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Vec<hn::RebindToSigned<D>> hidingIndex(D d, const SimdTraceInput& in, V x, V y) {
  const hn::RebindToSigned<D> di;
  const auto width = hn::Set(di, in.width);
  if (!in.nearest4) return hn::Add(hn::Mul(hn::ConvertTo(di, y), width), hn::ConvertTo(di, x));
  const auto half = hn::Set(d, 0.5f);
  const auto zero = hn::Zero(di);
  auto ix = hn::Min(hn::Max(hn::ConvertTo(di, hn::Floor(hn::Sub(x, half))), zero), hn::Set(di, in.width - 1));
  auto iy = hn::Min(hn::Max(hn::ConvertTo(di, hn::Floor(hn::Sub(y, half))), zero), hn::Set(di, in.height - 1));
  return hn::Add(hn::Mul(iy, width), ix);
}

// What the lanes of one vector found; lanes not yet traced keep status kTraceScalar.
template <class D>
struct LaneResults {
  hn::Vec<D> x, y, depth, weight;
  Lanes3<D> point;
  hn::Vec<hn::RebindToSigned<D>> status, settled;
};

// The view from eye a and from eye b onto point p turns by less than the cosine's angle:
// dot(a - p, b - p) > 0 and its square >= cosine^2 |a - p|^2 |b - p|^2. False where the
// squared lengths' product underflows to 0 or either product overflows (eyes on p, or
// extreme scales): the scalar test decides those.
template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Mask<D> viewKept(D d, const Lanes3<D>& p, const std::array<float, 3>& a, const std::array<float, 3>& b,
                                float cosine) {
  const V ax = hn::Sub(hn::Set(d, a[0]), p.x), ay = hn::Sub(hn::Set(d, a[1]), p.y), az = hn::Sub(hn::Set(d, a[2]), p.z);
  const V bx = hn::Sub(hn::Set(d, b[0]), p.x), by = hn::Sub(hn::Set(d, b[1]), p.y), bz = hn::Sub(hn::Set(d, b[2]), p.z);
  const V along = dot3(ax, ay, az, bx, by, bz);
  const V lengths2 = hn::Mul(dot3(ax, ay, az, ax, ay, az), dot3(bx, by, bz, bx, by, bz));
  const V along2 = hn::Mul(along, along);
  const auto representable = hn::And(hn::And(hn::IsFinite(along2), hn::IsFinite(lengths2)), hn::Gt(lengths2, hn::Zero(d)));
  return hn::And(hn::And(hn::Gt(along, hn::Zero(d)), representable),
                 hn::Ge(along2, hn::Mul(hn::Set(d, cosine * cosine), lengths2)));
}

// Relighter::needsReshade's common case for landed lanes of `route`'s object at raster
// (x, y): t0's uniformShadows word at the landing pixel is the node's (object, shadow
// bits), no light it sees changed, and (view-dependent materials) the view kept its
// direction. Only a certain "no" settles a lane; the rest ask the relighter.
template <class D, class V = hn::Vec<D>>
HWY_INLINE hn::Vec<hn::RebindToSigned<D>> settledLanes(D d, const SimdTraceInput& in, const SimdRoute& route,
                                                        uint32_t object, size_t i, hn::Mask<D> landed, V x, V y,
                                                        const Lanes3<D>& p) {
  const hn::RebindToSigned<D> di;
  const hn::RebindToUnsigned<D> du;
  const auto landedI = hn::RebindMask(di, landed);
  // Lanes that did not land would look up outside the map: they read word pair 0 instead.
  // Their x and y (possibly NaN) are zeroed before the conversion, which is undefined for NaN
  // on Highway's emulated target.
  const auto landing = hn::Add(hn::Mul(hn::ConvertTo(di, hn::IfThenElseZero(landed, y)), hn::Set(di, in.width)),
                               hn::ConvertTo(di, hn::IfThenElseZero(landed, x)));
  const auto word = hn::Add(landing, landing);
  const auto* words = reinterpret_cast<const int32_t*>(in.uniformShadowsT0);
  const auto bits = hn::BitCast(di, hn::LoadU(du, in.shadowBits + i));
  const auto agree = hn::And(hn::Eq(hn::GatherIndex(di, words, word), bits),
                             hn::Eq(hn::GatherIndex(di, words, hn::Add(word, hn::Set(di, 1))), hn::Set(di, static_cast<int32_t>(object))));
  const auto unchanged = hn::Eq(hn::And(bits, hn::Set(di, static_cast<int32_t>(route.changedLights))), hn::Zero(di));
  auto settled = hn::And(landedI, hn::And(agree, unchanged));
  if (route.viewDependent) settled = hn::And(settled, hn::RebindMask(di, viewKept(d, p, route.eyeT, route.eyeT0, in.viewChangeCosine)));
  return hn::IfThenElseZero(settled, hn::Set(di, 1));
}

// traceSample's rigid primary-node path for the lanes `mine` of pixels [i, i + lanes),
// whose nodes all lie on `route`'s object.
template <class D>
HWY_INLINE void traceObjectLanes(D d, const SimdTraceInput& in, const SimdRoute& route, uint32_t object, size_t i,
                                 hn::Mask<D> mine, LaneResults<D>& out) {
  const hn::RebindToSigned<D> di;
  const hn::RebindToUnsigned<D> du;
  const auto mineI = hn::RebindMask(di, mine);
  // Other objects' lanes may name faces this mesh lacks: they read face 0 instead.
  const auto face3 = hn::Mul(hn::IfThenElseZero(mineI, hn::BitCast(di, hn::LoadU(du, in.faceId + i))), hn::Set(di, 3));
  const Lanes3<D> p{hn::LoadU(d, in.pointX + i), hn::LoadU(d, in.pointY + i), hn::LoadU(d, in.pointZ + i)};
  const auto signedAreaT = hn::LoadU(d, in.areaT + i);

  const auto zero = hn::Zero(d);
  const auto depth = affineRow(d, &route.rows[8], p.x, p.y, p.z);
  const auto inverseDepth = hn::Div(hn::Set(d, 1.f), depth);
  const auto x = hn::Mul(affineRow(d, &route.rows[0], p.x, p.y, p.z), inverseDepth);
  const auto y = hn::Mul(affineRow(d, &route.rows[4], p.x, p.y, p.z), inverseDepth);
  const auto inside = hn::And(hn::And(hn::Ge(x, zero), hn::Ge(y, zero)),
                              hn::And(hn::Lt(x, hn::Set(d, static_cast<float>(in.width))),
                                      hn::Lt(y, hn::Set(d, static_cast<float>(in.height)))));
  const auto onscreen = hn::And(mine, hn::And(hn::Gt(depth, hn::Set(d, 1e-6f)), inside));
  // Off-screen lanes would look up outside the table: they read entry 0 instead (their x and
  // y, possibly NaN, zeroed before hidingIndex converts them).
  const auto lookup = hn::IfThenElseZero(hn::RebindMask(di, onscreen),
                                         hidingIndex(d, in, hn::IfThenElseZero(onscreen, x), hn::IfThenElseZero(onscreen, y)));
  const auto behind = hn::Gt(depth, hn::Mul(hn::GatherIndex(d, in.hidingDepth, lookup), hn::Set(d, 1.f + kHiddenDepthTolerance)));
  const Lanes3<D> normal = faceNormals(d, route.faceNormals, face3);
  const auto facingT0 = facing(d, normal, p, route.eyeT0);
  // facesPositive: the sign bit of the frame's signed area is clear.
  const auto facingTPositive = hn::RebindMask(d, hn::Not(hn::Gt(hn::Zero(di), hn::BitCast(di, signedAreaT))));
  const auto turned = hn::Xor(hn::Gt(facingT0, zero), facingTPositive);

  auto status = hn::IfThenElse(hn::RebindMask(di, hn::Or(behind, turned)), hn::Set(di, int32_t(TraceOutcome::Hidden)),
                               hn::Set(di, int32_t(TraceOutcome::Landed)));
  status = hn::IfThenElse(hn::RebindMask(di, onscreen), status, hn::Set(di, int32_t(TraceOutcome::Offscreen)));
  out.status = hn::IfThenElse(mineI, status, out.status);
  if (in.uniformShadowsT0) {
    const auto landed = hn::RebindMask(d, hn::Eq(status, hn::Set(di, int32_t(TraceOutcome::Landed))));
    out.settled = hn::IfThenElse(mineI, settledLanes(d, in, route, object, i, hn::And(mine, landed), x, y, p), out.settled);
  }
  out.x = hn::IfThenElse(mine, x, out.x);
  out.y = hn::IfThenElse(mine, y, out.y);
  out.depth = hn::IfThenElse(mine, depth, out.depth);
  out.weight = hn::IfThenElse(mine, densityWeight(d, in, route, facingT0, hn::Abs(signedAreaT), inverseDepth), out.weight);
  out.point = {hn::IfThenElse(mine, p.x, out.point.x), hn::IfThenElse(mine, p.y, out.point.y),
               hn::IfThenElse(mine, p.z, out.point.z)};
}

// traceSample's miss path for the lanes `mine` of pixels [i, i + lanes): the background
// stays where it was sampled, and is hidden where t0 shows a surface all around it.
template <class D>
HWY_INLINE void traceMissLanes(D d, const SimdTraceInput& in, size_t i, hn::Mask<D> mine, LaneResults<D>& out) {
  const hn::RebindToSigned<D> di;
  // PrimaryHits holds a miss's raster position (column + offset, as traceSample sums it);
  // the other lanes hold object-space points, zeroed so that hidingIndex's conversion is
  // defined. A miss's position is finite (the reader refuses offsets outside [0, 1)) and may
  // round up onto the far edge, which hidingIndex clamps. Neighbourhood9 looks up the
  // sample's own pixel, as traceSample does.
  const auto x = hn::IfThenElseZero(mine, hn::LoadU(d, in.pointX + i));
  const auto y = hn::IfThenElseZero(mine, hn::LoadU(d, in.pointY + i));
  const auto lookup = in.nearest4 ? hidingIndex(d, in, x, y) : hn::Iota(di, static_cast<int32_t>(i));
  const auto hidden = hn::IsFinite(hn::GatherIndex(d, in.hidingDepth, lookup));
  const auto status = hn::IfThenElse(hn::RebindMask(di, hidden), hn::Set(di, int32_t(TraceOutcome::Hidden)),
                                     hn::Set(di, int32_t(TraceOutcome::Landed)));
  const auto mineI = hn::RebindMask(di, mine);
  out.status = hn::IfThenElse(mineI, status, out.status);
  out.x = hn::IfThenElse(mine, x, out.x);
  out.y = hn::IfThenElse(mine, y, out.y);
  out.depth = hn::IfThenElse(mine, hn::Inf(d), out.depth);
  out.weight = hn::IfThenElse(mine, hn::Set(d, 1.f), out.weight);
}

// The landed lanes' colour (GBufferFrame::pixelColour's arithmetic) and packed record
// (BoxSampleLayout::pack's) into block entries [k, k + lanes); other lanes' entries are unused.
template <class D>
HWY_INLINE void packLanes(D d, const SimdTraceInput& in, size_t i, size_t k, const LaneResults<D>& out,
                          hn::Vec<hn::RebindToUnsigned<D>> objects, SimdTraceBlock& block) {
  const hn::RebindToSigned<D> di;
  const hn::RebindToUnsigned<D> du;
  auto r = hn::LoadU(d, in.colourR + i), g = hn::LoadU(d, in.colourG + i), b = hn::LoadU(d, in.colourB + i);
  if (in.colourOfNode0) {  // x 1 is exact; 0 + turns -0 into +0 as the sum does
    r = hn::Add(hn::Zero(d), r);
    g = hn::Add(hn::Zero(d), g);
    b = hn::Add(hn::Zero(d), b);
  }
  hn::StoreU(r, d, block.r.data() + k);
  hn::StoreU(g, d, block.g.data() + k);
  hn::StoreU(b, d, block.b.data() + k);
  // In quarter pixels, as pack(). Lanes that did not land may hold anything (NaN too): they
  // are zeroed before the conversion, and their key is unused.
  const auto landed = hn::RebindMask(d, hn::Eq(out.status, hn::Set(di, int32_t(TraceOutcome::Landed))));
  const auto four = hn::Set(d, 4.f);
  const auto qx = hn::ConvertTo(di, hn::Mul(hn::IfThenElseZero(landed, out.x), four));
  const auto qy = hn::ConvertTo(di, hn::Mul(hn::IfThenElseZero(landed, out.y), four));
  const auto px = hn::ShiftRight<2>(qx), py = hn::ShiftRight<2>(qy);
  // A miss at its pixel's far edge can round up onto the image's edge (column + offset ==
  // width): pack() drops such a sample, and so do the lanes, by band -1.
  const auto inImage = hn::And(hn::Lt(px, hn::Set(di, in.width)), hn::Lt(py, hn::Set(di, in.height)));
  // Filed: landed, and a miss (never re-shaded), or re-shading settled in the lanes, or none to decide.
  auto filed = hn::RebindMask(di, landed);
  if (in.reshadeUnsettled)
    filed = hn::And(filed, hn::Or(hn::RebindMask(di, hn::Eq(objects, hn::Set(du, kNone))), hn::Ne(out.settled, hn::Zero(di))));
  const auto band = hn::IfThenElse(filed, hn::IfThenElse(inImage, hn::ShiftRight<kFlowBandShift>(py), hn::Set(di, -1)),
                                   hn::Set(di, kBandUnfiled));
  const auto cell = hn::Add(hn::Mul(hn::And(py, hn::Set(di, kFlowBandRows - 1)), hn::Set(di, in.width)), px);
  const auto three = hn::Set(di, 3);
  const auto stratum = hn::Add(hn::And(qx, three), hn::ShiftLeft<2>(hn::And(qy, three)));
  const auto code = hn::IfThenElse(hn::Eq(objects, hn::Set(du, kNone)), hn::Set(du, in.boxBackground), objects);
  const auto key = hn::Or(hn::ShiftLeftSame(hn::BitCast(di, code), in.boxCellBits + 4),
                          hn::Or(hn::ShiftLeft<4>(cell), stratum));
  hn::StoreU(band, di, block.band.data() + k);
  hn::StoreU(key, di, block.key.data() + k);
}

// Pixels [i, i + lanes) into block entries [k, k + lanes): one pass per object among the
// lanes (usually one), so every pass reads one route and one mesh.
template <class D>
HWY_INLINE void traceLanes(D d, const SimdTraceInput& in, size_t i, size_t k, SimdTraceBlock& block) {
  const hn::RebindToSigned<D> di;
  const hn::RebindToUnsigned<D> du;
  const auto objects = hn::LoadU(du, in.objectId + i);
  uint32_t ids[HWY_MAX_BYTES / sizeof(uint32_t)];
  hn::StoreU(objects, du, ids);
  const auto zero = hn::Zero(d);
  LaneResults<D> out{zero, zero, zero, zero, {zero, zero, zero}, hn::Set(di, kTraceScalar), hn::Zero(di)};
  const auto misses = hn::Eq(objects, hn::Set(du, kNone));
  if (!hn::AllFalse(du, misses)) traceMissLanes(d, in, i, hn::RebindMask(d, misses), out);
  auto pending = hn::Not(misses);
  while (!hn::AllFalse(du, pending)) {
    uint32_t object = ids[hn::FindFirstTrue(du, pending)];
    auto mine = hn::And(pending, hn::Eq(objects, hn::Set(du, object)));
    pending = hn::AndNot(mine, pending);
    if (object < in.objectCount && in.routes[object].simd)
      traceObjectLanes(d, in, in.routes[object], object, i, hn::RebindMask(d, mine), out);
  }
  hn::StoreU(out.status, di, block.status.data() + k);
  hn::StoreU(out.settled, di, block.settled.data() + k);
  hn::StoreU(out.x, d, block.x.data() + k);
  hn::StoreU(out.y, d, block.y.data() + k);
  hn::StoreU(out.depth, d, block.depth.data() + k);
  hn::StoreU(out.weight, d, block.weight.data() + k);
  hn::StoreU(out.point.x, d, block.px.data() + k);
  hn::StoreU(out.point.y, d, block.py.data() + k);
  hn::StoreU(out.point.z, d, block.pz.data() + k);
  if (in.packBoxes) packLanes(d, in, i, k, out, objects, block);
}

void TraceBlock(const SimdTraceInput& in, size_t begin, size_t count, SimdTraceBlock& block) {
  const hn::ScalableTag<float> d;
  const size_t lanes = hn::Lanes(d);
  size_t k = 0;
  for (; k + lanes <= count; k += lanes) traceLanes(d, in, begin + k, k, block);
  for (; k < count; ++k) {  // a range's last pixels short of a vector
    block.status[k] = kTraceScalar;
    block.band[k] = kBandUnfiled;
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace pixtrace
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <bit>
#include <cstdlib>
#include <cstring>

namespace pixtrace {

HWY_EXPORT(TraceBlock);

void traceBlockSimd(const SimdTraceInput& input, size_t begin, size_t count, SimdTraceBlock& out) {
  HWY_DYNAMIC_DISPATCH(TraceBlock)(input, begin, count, out);
}

std::vector<std::string> simdTargetNames() {
  std::vector<std::string> names;
  for (int64_t target : hwy::SupportedAndGeneratedTargets()) names.emplace_back(hwy::TargetName(target));
  return names;
}

void pinSimdTarget(int k) {
  hwy::SetSupportedTargetsForTest(0);  // back to every target, the best chosen at the next call
  if (k < 0) return;
  std::vector<int64_t> targets = hwy::SupportedAndGeneratedTargets();
  if (static_cast<size_t>(k) < targets.size()) hwy::SetSupportedTargetsForTest(targets[k]);
}

namespace {

// PIXTRACE_SCALAR_TRACE set (and not "0") keeps every tracer on the scalar path, for
// comparing the two paths' outputs file by file.
bool scalarForced() {
  static const bool forced = [] {
    const char* value = std::getenv("PIXTRACE_SCALAR_TRACE");
    return value && *value && std::strcmp(value, "0") != 0;
  }();
  return forced;
}

// PIXTRACE_SIMD_TARGET=NAME (one of simdTargetNames(), e.g. AVX2) runs that target instead
// of the best, for measuring the targets against each other.
void pinTargetFromEnvironment() {
  static const bool once = [] {
    const char* name = std::getenv("PIXTRACE_SIMD_TARGET");
    std::vector<std::string> names = simdTargetNames();
    for (size_t k = 0; name && k < names.size(); ++k)
      if (names[k] == name) pinSimdTarget(static_cast<int>(k));
    return true;
  }();
  (void)once;
}

static_assert(sizeof(Vec3) == 3 * sizeof(float), "the lanes read Vec3 arrays as floats");

// `route` as the lanes read it; `viewDependent`: whether the object's material shades
// differently seen from elsewhere (Relighter::viewDependent; false without a relighter).
SimdRoute simdRoute(const ObjectRoute& route, const Mesh& mesh, bool viewDependent) {
  SimdRoute s;
  s.viewDependent = viewDependent;
  const Mat4& m = route.toRasterT0;
  for (int c = 0; c < 4; ++c) {
    s.rows[c] = m(0, c);
    s.rows[4 + c] = m(1, c);
    s.rows[8 + c] = m(3, c);
  }
  s.eyeT0 = {route.viewT0.eye.x, route.viewT0.eye.y, route.viewT0.eye.z};
  s.eyeT = {route.viewT.eye.x, route.viewT.eye.y, route.viewT.eye.z};
  s.changedLights = route.changedLights;
  s.scaleT0 = route.viewT0.scale;
  // Deformed objects (their own vertices at t0) and mirrored routes keep the scalar path.
  s.simd = !route.positionsT0 && route.mirror == kNone && !mesh.triangles.empty();
  if (!s.simd) return s;
  s.faceNormals = &route.faceNormalsT0->data()->x;
  return s;
}

}  // namespace

void NodeTracer::prepareSimd() {
  pinTargetFromEnvironment();
  simdApplies_ = slot_ == 0 && !scalarForced();
  simd_ = simdApplies_;
  reshadePair_ = relighter_ && source_.frame != target_.frame;
  if (!simdApplies_) return;
  const Scene& scene = *geometry_.scene;
  for (uint32_t o = 0; o < routes_.size(); ++o)
    simdRoutes_.push_back(simdRoute(routes_[o], scene.meshes[scene.objects[o].mesh],
                                    relighter_ && relighter_->viewDependent(o)));
  const NodeLayer& node = source_.gbuffer.nodes[0];
  simdInput_.objectId = node.objectId.data();
  simdInput_.faceId = node.faceId.data();
  simdInput_.pointX = source_.primary.x.data();
  simdInput_.pointY = source_.primary.y.data();
  simdInput_.pointZ = source_.primary.z.data();
  simdInput_.areaT = source_.primary.area.data();
  simdInput_.routes = simdRoutes_.data();
  simdInput_.objectCount = static_cast<uint32_t>(simdRoutes_.size());
  simdInput_.width = target_.gbuffer.width;
  simdInput_.height = target_.gbuffer.height;
  simdInput_.focalRatio2 = focalRatio2_;
  simdInput_.nearest4 = hiddenTest_ != HiddenTest::Neighbourhood9;
  simdInput_.hidingDepth = simdInput_.nearest4 ? target_.depthMax2x2[0].data() : target_.depthMax3x3[0].data();
  if (tracedPaths_ <= 1) {  // nodeColour is pixelColour: the lanes read it
    const GBufferFrame& g = source_.gbuffer;
    const bool derived = !g.r.empty();
    simdInput_.colourR = derived ? g.r.data() : node.r.data();
    simdInput_.colourG = derived ? g.g.data() : node.g.data();
    simdInput_.colourB = derived ? g.b.data() : node.b.data();
    simdInput_.colourOfNode0 = !derived;
  }
  if (reshadePair_ && relighter_->settlesInLanes() && !target_.uniformShadows[0].empty()) {
    static_assert(std::endian::native == std::endian::little, "uniformShadows' words are read as (bits, object) pairs");
    simdInput_.shadowBits = node.shadowBits.data();
    simdInput_.uniformShadowsT0 = reinterpret_cast<const uint32_t*>(target_.uniformShadows[0].data());
    // A margin far above the lanes' rounding (a few ulp) and far below the angle's (4e-5).
    simdInput_.viewChangeCosine = Relighter::kViewChangeCosine + 4e-6f;
  }
}

}  // namespace pixtrace
#endif  // HWY_ONCE
