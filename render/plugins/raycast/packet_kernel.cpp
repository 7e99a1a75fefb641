// SPDX-License-Identifier: Apache-2.0
// The packet march, compiled once per Highway target (foreach_target.h
// re-includes this file for each). The scalar reference is marchScalar in
// ray_march.h; both accumulate in the same two regimes with compensated
// colour sums, so they agree to rounding.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "plugins/raycast/packet_kernel.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "plugins/raycast/macrocells.h"
#include "plugins/raycast/packet_kernel.h"
#include "plugins/raycast/preintegration.h"
#include "plugins/raycast/step_levels.h"

HWY_BEFORE_NAMESPACE();
namespace kiln::render::raycast {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;
using DU = hn::RebindToUnsigned<DF>;
using VF = hn::Vec<DF>;
using VI = hn::Vec<DI>;
using MF = hn::Mask<DF>;

// Float to int32, truncating. Every value converted here (cell indices of a
// brick under 2^31 cells, table positions, step counts under 1e9) is in
// range, so x86 skips Highway's overflow fix-up (three more instructions
// per conversion, five conversions per sample).
HWY_INLINE VI ToIndex(VF v) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  return VI{_mm512_cvttps_epi32(v.raw)};
#elif HWY_TARGET == HWY_AVX2
  return VI{_mm256_cvttps_epi32(v.raw)};
#elif HWY_TARGET == HWY_SSE4 || HWY_TARGET == HWY_SSSE3
  return VI{_mm_cvttps_epi32(v.raw)};
#else
  return hn::ConvertTo(DI(), v);
#endif
}

// Gathers that load only the active lanes: lanes whose rays have ended or
// are skipping empty space cost nothing (Highway 1.0 has no masked gather;
// on targets without one, every lane loads index 0 or its own index).
HWY_INLINE VF GatherFloats(MF active, const float* base, VI index) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  return VF{_mm512_mask_i32gather_ps(_mm512_setzero_ps(), active.raw, index.raw, base, 4)};
#elif HWY_TARGET == HWY_AVX2
  return VF{_mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, index.raw, active.raw, 4)};
#else
  return hn::IfThenElseZero(active, hn::GatherIndex(DF(), base, index));
#endif
}

// Where lanes load 16 bytes each and transpose within 128-bit blocks
// instead of gathering: four gathers would load each of 4 floats of each
// lane on its own, and gathers are slow where they exist (AMD's Zen; on
// this 2-core EPYC the thin reference render went 142 -> 154 M samples/s
// for float cells from the table alone) or emulated.
// On Intel's AVX-512 too (a 2.6 GHz Xeon with VBMI2 and VNNI, one thread,
// the thin reference render): 16-lane gathers ran at 146 / 157 M samples/s
// (float / byte cells), the 8-lane AVX2 loads at 190-195 / 183-195, and
// these loads at 16 lanes (four blocks) at 247-255 / 231-234.
// (Set anew for each target this file is compiled for.)
#undef KILN_LANE_LOADS
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL || HWY_TARGET == HWY_AVX2 || HWY_TARGET == HWY_SSE4
#define KILN_LANE_LOADS 1
#else
#define KILN_LANE_LOADS 0
#endif
#if KILN_LANE_LOADS
using V4 = hn::Vec128<float>;

// load(lane) gives 4 floats per lane; out[i] is every lane's float i.
template <class LaneLoad>
HWY_INLINE void TransposeLanes(const LaneLoad& load, VF& x0, VF& x1, VF& x2, VF& x3) {
  const DF df;
  // Row k holds lane k + 4i's floats in block i.
  const auto row = [&](std::size_t k) {
#if HWY_TARGET == HWY_SSE4
    (void)df;
    return load(k);
#elif HWY_TARGET == HWY_AVX2
    return hn::Combine(df, load(k + 4), load(k));
#else
    const hn::Half<DF> dh;
    return hn::Combine(df, hn::Combine(dh, load(k + 12), load(k + 8)), hn::Combine(dh, load(k + 4), load(k)));
#endif
  };
  const VF t0 = row(0), t1 = row(1), t2 = row(2), t3 = row(3);
  const VF lo01 = hn::InterleaveLower(t0, t1), lo23 = hn::InterleaveLower(t2, t3);         // a0 a1 b0 b1, a2 a3 b2 b3
  const VF hi01 = hn::InterleaveUpper(df, t0, t1), hi23 = hn::InterleaveUpper(df, t2, t3);  // c0 c1 d0 d1, c2 c3 d2 d3
  const hn::Repartition<std::uint64_t, DF> d64;
  const auto lower = [&](VF x, VF y) { return hn::BitCast(df, hn::InterleaveLower(hn::BitCast(d64, x), hn::BitCast(d64, y))); };
  const auto upper = [&](VF x, VF y) {
    return hn::BitCast(df, hn::InterleaveUpper(d64, hn::BitCast(d64, x), hn::BitCast(d64, y)));
  };
  x0 = lower(lo01, lo23), x1 = upper(lo01, lo23), x2 = lower(hi01, hi23), x3 = upper(hi01, hi23);
}
#endif

// Every lane's 4-float entry of a table (premultiplied RGBA at float offset
// `entry`) as four channel vectors. Lanes outside `active` give whatever
// their entry holds (zeros where gathered): every caller masks what it adds
// (Accumulate), and table entries are finite.
HWY_INLINE void LoadEntries(MF active, const float* table, VI entry, VF& r, VF& g, VF& b, VF& a) {
#if KILN_LANE_LOADS
  (void)active;
  HWY_ALIGN std::int32_t at[kMaxPacketLanes];
  hn::Store(entry, DI(), at);
  TransposeLanes([&](std::size_t lane) { return hn::LoadU(hn::Full128<float>(), table + at[lane]); }, r, g, b, a);
#else
  r = GatherFloats(active, table, entry), g = GatherFloats(active, table + 1, entry);
  b = GatherFloats(active, table + 2, entry), a = GatherFloats(active, table + 3, entry);
#endif
}

// Four bytes from each byte offset, active lanes only.
HWY_INLINE VI GatherWords(MF active, const void* base, VI offset) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  return VI{_mm512_mask_i32gather_epi32(_mm512_setzero_si512(), active.raw, offset.raw, base, 1)};
#elif HWY_TARGET == HWY_AVX2
  return VI{_mm256_mask_i32gather_epi32(_mm256_setzero_si256(), static_cast<const int*>(base), offset.raw,
                                        _mm256_castps_si256(active.raw), 1)};
#else
  return hn::IfThenElseZero(hn::RebindMask(DI(), active),
                            hn::GatherOffset(DI(), static_cast<const std::int32_t*>(base), offset));
#endif
}

// The empty-space block of local cell index i along one axis of n blocks.
HWY_INLINE VI BlockOf(VI i, int n) {
  const DI di;
  return hn::Min(hn::Max(hn::ShiftRight<MacrocellGrid::kShift>(i), hn::Zero(di)), hn::Set(di, n - 1));
}

// Steps until u leaves the blocks [blk + 1 - reach, blk + reach) along one
// axis (1e9 when d = 0): its own block for reach 1, its leap's cube beyond.
// `inverse` is 1 / d, so a jump costs no division (its rounding is within
// MacrocellGrid::surelyInside's margin).
HWY_INLINE VF StepsToFace(VF u, VF d, VF inverse, VI blk, VI reach) {
  const DF df;
  const DI di;
  const VF zero = hn::Zero(df);
  const VF lo = hn::ConvertTo(df, hn::ShiftLeft<MacrocellGrid::kShift>(hn::Sub(hn::Add(blk, hn::Set(di, 1)), reach)));
  const VF hi = hn::ConvertTo(df, hn::ShiftLeft<MacrocellGrid::kShift>(hn::Add(blk, reach)));
  const VF up = hn::Mul(hn::Sub(hi, u), inverse), down = hn::Mul(hn::Sub(lo, u), inverse);
  return hn::IfThenElse(hn::Gt(d, zero), up, hn::IfThenElse(hn::Lt(d, zero), down, hn::Set(df, 1e9f)));
}

// Compensated (Kahan) sum += term, per lane.
HWY_INLINE void Kahan(VF& sum, VF& comp, VF term) {
  const VF y = hn::Sub(term, comp), t = hn::Add(sum, y);
  comp = hn::Sub(hn::Sub(t, sum), y);
  sum = t;
}

HWY_INLINE VF Lerp(VF p, VF q, VF w) { return hn::MulAdd(w, hn::Sub(q, p), p); }

// 1-byte cells at index and index + 1 from one 4-byte gather (never past the array).
HWY_INLINE void CellPair(const PacketContext& c, MF active, VI index, VF& first, VF& second) {
  const DF df;
  const DI di;
  const DU du;
  const VI past = hn::Max(hn::Sub(index, hn::Set(di, c.lastReadable)), hn::Zero(di));
  const VI word = GatherWords(active, c.values, hn::Sub(index, past));
  const auto bits = hn::Shr(hn::BitCast(du, word), hn::BitCast(du, hn::ShiftLeft<3>(past)));
  const auto byte = hn::Set(du, 0xffu);
  first = hn::ConvertTo(df, hn::BitCast(di, hn::And(bits, byte)));
  second = hn::ConvertTo(df, hn::BitCast(di, hn::And(hn::ShiftRight<8>(bits), byte)));
}

// One classified sample (or pre-integrated step) over each lane in
// `active`, front to back, in the two regimes of accumulate() (ray_march.h);
// depth cueing fades colour, not opacity, by the ray parameter at j.
template <PacketEffect Effect>
HWY_INLINE void Accumulate(MF active, VF sr, VF sg, VF sb, VF sa, VI j, VF tStart, VF tStep, VF cue, VF cueNear,
                           VF cueScale, VF& r, VF& g, VF& b, VF& a, VF& tr, VF& cr, VF& cg, VF& cb) {
  const DF df;
  const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f);
  const MF thick = hn::Ge(a, hn::Set(df, 0.5f));
  const VF opacityWeight = hn::IfThenElseZero(active, hn::IfThenElse(thick, tr, hn::Sub(one, a)));
  VF transmit = opacityWeight;
  if constexpr (Effect == PacketEffect::DepthCue) {
    const VF t = hn::MulAdd(hn::ConvertTo(df, j), tStep, tStart);
    const VF f = hn::Min(hn::Max(hn::Mul(hn::Sub(t, cueNear), cueScale), zero), one);
    transmit = hn::Mul(transmit, hn::NegMulAdd(cue, f, one));
  } else {
    (void)j, (void)tStart, (void)tStep, (void)cue, (void)cueNear, (void)cueScale;
  }
  Kahan(r, cr, hn::Mul(transmit, sr));
  Kahan(g, cg, hn::Mul(transmit, sg));
  Kahan(b, cb, hn::Mul(transmit, sb));
  const VF thinA = hn::MulAdd(opacityWeight, sa, a);
  const VF thickT = hn::NegMulAdd(hn::IfThenElseZero(active, tr), sa, tr);
  tr = hn::IfThenElse(thick, thickT, hn::Sub(one, thinA));
  a = hn::IfThenElse(thick, hn::Sub(one, thickT), thinA);
}

// What a layered march carries per lane, as arrays (scalable vectors
// cannot be struct members), handed to NextLayer.
struct LayerLanes {
  HWY_ALIGN float r[kMaxPacketLanes], g[kMaxPacketLanes], b[kMaxPacketLanes], a[kMaxPacketLanes];
  HWY_ALIGN float tr[kMaxPacketLanes], cr[kMaxPacketLanes], cg[kMaxPacketLanes], cb[kMaxPacketLanes];
  HWY_ALIGN std::int32_t j[kMaxPacketLanes], len[kMaxPacketLanes], end[kMaxPacketLanes], layer[kMaxPacketLanes];
  std::uint8_t ending[(kMaxPacketLanes + 7) / 8 + 8] = {};
};

// Lanes marked ending give their colour to their layer and start the next
// one clear; an opaque layer's remaining samples are hidden, so skipped.
// Called once per layer boundary a packet crosses, not per sample.
HWY_NOINLINE void NextLayer(const PacketContext& c, const PacketLane* lanes, int layers, std::size_t n,
                            PremultipliedRgba* out, LayerLanes& s) {
  for (std::size_t l = 0; l < n; ++l) {
    if (!((s.ending[l / 8] >> (l % 8)) & 1u)) continue;
    const bool opaque = s.a[l] >= c.stopAt;
    if (s.layer[l] < layers)
      out[static_cast<std::size_t>(s.layer[l]) * kMaxPacketLanes + l] = {s.r[l], s.g[l], s.b[l], opaque ? 1.0f : s.a[l]};
    if (opaque) s.j[l] = std::max(s.j[l], s.end[l]);
    int k = s.layer[l] + 1;
    while (k < layers && lanes[l].ends[k] <= s.j[l]) ++k;  // layers jumped over are clear
    s.layer[l] = k;
    if (k >= layers) s.j[l] = s.len[l], s.end[l] = std::numeric_limits<std::int32_t>::max();
    else s.end[l] = lanes[l].ends[k];
    s.r[l] = s.g[l] = s.b[l] = s.a[l] = s.cr[l] = s.cg[l] = s.cb[l] = 0, s.tr[l] = 1;
  }
}

// Layered: each lane's run crosses `layers` shell layers (PacketLane::ends);
// as a lane reaches the end of one (or turns opaque in it), its colour is
// that layer's pixel, out[layer * kMaxPacketLanes + lane], and it goes on
// with a clear accumulator: one march per ray for every shell.
// Segments: pre-integrated steps (PacketContext::segments); each lane first
// reads the value at its run's start (and after each jump over empty space)
// as the front of its next step, then per iteration the back.
// Budget: error-budget steps (PacketContext::stepLevels).
template <bool Bytes, PacketEffect Effect, bool Layered = false, bool Segments = false, bool Budget = false>
HWY_NOINLINE std::uint64_t March(const PacketContext& c, const PacketLane* lanes, PremultipliedRgba* out,
                               std::uint64_t& taken, int layers = 1) {
  const DF df;
  const DI di;
  const std::size_t n = hn::Lanes(df);
  HWY_ALIGN float u0[3][kMaxPacketLanes], du[3][kMaxPacketLanes], runStart[kMaxPacketLanes];
  HWY_ALIGN std::int32_t steps[kMaxPacketLanes], live[kMaxPacketLanes], phases[kMaxPacketLanes];
  for (std::size_t l = 0; l < n; ++l) {
    phases[l] = lanes[l].phase;
    for (int a = 0; a < 3; ++a) u0[a][l] = lanes[l].u0[a], du[a][l] = lanes[l].du[a];
    runStart[l] = lanes[l].t0;
    // castRays gives longer runs to the scalar loop; the clamp only keeps the cast in range.
    steps[l] = lanes[l].active ? static_cast<std::int32_t>(std::min(lanes[l].steps, kMaxLaneSteps)) : 0;
    live[l] = lanes[l].active ? 1 : 0;
  }
  const VF ux0 = hn::Load(df, u0[0]), uy0 = hn::Load(df, u0[1]), uz0 = hn::Load(df, u0[2]);
  const VF dux = hn::Load(df, du[0]), duy = hn::Load(df, du[1]), duz = hn::Load(df, du[2]);
  const VF invX = hn::Div(hn::Set(df, 1.0f), dux), invY = hn::Div(hn::Set(df, 1.0f), duy), invZ = hn::Div(hn::Set(df, 1.0f), duz);
  const VI len = hn::Load(di, steps);
  const VI one_i = hn::Set(di, 1);
  VI j = hn::Zero(di);
  const VF zero = hn::Zero(df), one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f), stop = hn::Set(df, c.stopAt);
  VF r = zero, g = zero, b = zero, a = zero;
  VF tr = one;                   // transmittance, exact once a lane is past half opacity
  VF cr = zero, cg = zero, cb = zero;  // Kahan compensation of the colour sums
  [[maybe_unused]] VF brightest = hn::Set(df, -1.0f);  // maximum-intensity projection
  [[maybe_unused]] const VF tStart = hn::Load(df, runStart), tStep = hn::Set(df, c.step), cue = hn::Set(df, c.cue),
                            cueNear = hn::Set(df, c.cueNear), cueScale = hn::Set(df, c.cueScale);
  const VI sy = hn::Set(di, c.strideY), sz = hn::Set(di, c.strideZ), syz = hn::Add(sy, sz);
  const VF scale = hn::Set(df, c.scale), offset = hn::Set(df, c.offset);
  const VF tableLast = hn::Set(df, static_cast<float>(c.tableLast));
  const VI nbx = hn::Set(di, c.blocks[0]), nby = hn::Set(di, c.blocks[1]);
  MF running = hn::RebindMask(df, hn::Gt(hn::Load(di, live), hn::Zero(di)));
  MF redo = hn::FirstN(df, 0);
  [[maybe_unused]] VF front = zero;       // Segments: each lane's step front, as a table position
  [[maybe_unused]] MF needFront = running;  // Segments: lanes whose front is still to be read
  [[maybe_unused]] const VF lastX = hn::Set(df, c.lastPosition[0]), lastY = hn::Set(df, c.lastPosition[1]),
                            lastZ = hn::Set(df, c.lastPosition[2]);
  [[maybe_unused]] const VI phase = hn::Load(di, phases);
  // Segments: where a step's end at (fractional) sample jb is read, clamped into the array.
  [[maybe_unused]] const auto endAt = [&](VF jb, VF& x, VF& y, VF& z) {
    x = hn::Min(hn::Max(hn::MulAdd(jb, dux, ux0), zero), lastX);
    y = hn::Min(hn::Max(hn::MulAdd(jb, duy, uy0), zero), lastY);
    z = hn::Min(hn::Max(hn::MulAdd(jb, duz, uz0), zero), lastZ);
  };
  std::uint64_t count = 0;
  [[maybe_unused]] LayerLanes lanesState;
  if constexpr (Layered) {
    for (std::size_t l = 0; l < n; ++l) {
      int k = 0;
      while (lanes[l].active && k < layers && lanes[l].ends[k] == 0) ++k;
      lanesState.layer[l] = k;
      lanesState.end[l] = lanes[l].active && k < layers ? lanes[l].ends[k] : 0;
      lanesState.len[l] = steps[l];
    }
  }
  [[maybe_unused]] VI endOfLayer = Layered ? hn::Load(di, lanesState.end) : hn::Zero(di);
  // The lanes' layer ends as rows of one array (as marchLayersTogether lays
  // them out), so the vector hand-over can gather them.
  [[maybe_unused]] bool endsInRows = Layered && lanes[0].ends != nullptr;
  if constexpr (Layered)
    for (std::size_t l = 1; l < n && endsInRows; ++l) endsInRows = lanes[l].ends == lanes[0].ends + l * static_cast<std::size_t>(layers);
  for (;;) {
    if constexpr (Layered) {
      const MF marching = hn::AndNot(redo, running);
      const MF atEnd = hn::RebindMask(df, hn::Gt(hn::Add(j, one_i), endOfLayer));
      const MF ending = hn::And(marching, hn::Or(atEnd, hn::Ge(a, stop)));
      if (endsInRows && hn::AllTrue(df, ending) &&
          hn::AllTrue(di, hn::Eq(hn::Load(di, lanesState.layer), hn::Set(di, lanesState.layer[0]))) &&
          lanesState.layer[0] < layers) {
        // Every lane leaves the same layer at once (the view from the
        // shells' centre): the hand-over in vectors, the accumulators kept in
        // registers (as NextLayer does it lane by lane).
        const int k0 = lanesState.layer[0];
        const MF opaque = hn::Ge(a, stop);
        hn::StoreInterleaved4(r, g, b, hn::IfThenElse(opaque, one, a), df, &out[static_cast<std::size_t>(k0) * kMaxPacketLanes].r);
        j = hn::IfThenElse(hn::RebindMask(di, opaque), hn::Max(j, endOfLayer), j);
        const VI layersV = hn::Set(di, layers), lastLayer = hn::Set(di, layers - 1);
        const VI rowStart = hn::Mul(hn::Iota(di, 0), layersV);  // lane l's ends: row l of `layers`
        VI k = hn::Set(di, k0 + 1), nextEnd;
        for (;;) {  // layers jumped over are clear
          nextEnd = hn::GatherIndex(di, lanes[0].ends, hn::Add(rowStart, hn::Min(k, lastLayer)));
          const auto skip = hn::AndNot(hn::Gt(nextEnd, j), hn::Lt(k, layersV));
          if (hn::AllFalse(di, skip)) break;
          k = hn::IfThenElse(skip, hn::Add(k, one_i), k);
        }
        const auto past = hn::Not(hn::Lt(k, layersV));
        endOfLayer = hn::IfThenElse(past, hn::Set(di, std::numeric_limits<std::int32_t>::max()), nextEnd);
        j = hn::IfThenElse(past, len, j);
        hn::Store(k, di, lanesState.layer);
        r = g = b = a = cr = cg = cb = zero;
        tr = one;
      } else if (!hn::AllFalse(df, ending)) {
        // Through arrays: the accumulators never have their address taken,
        // so they stay in registers in the loop.
        hn::StoreMaskBits(df, ending, lanesState.ending);
        hn::Store(r, df, lanesState.r), hn::Store(g, df, lanesState.g), hn::Store(b, df, lanesState.b);
        hn::Store(a, df, lanesState.a), hn::Store(tr, df, lanesState.tr), hn::Store(cr, df, lanesState.cr);
        hn::Store(cg, df, lanesState.cg), hn::Store(cb, df, lanesState.cb), hn::Store(j, di, lanesState.j);
        hn::Store(endOfLayer, di, lanesState.end);
        NextLayer(c, lanes, layers, n, out, lanesState);
        r = hn::Load(df, lanesState.r), g = hn::Load(df, lanesState.g), b = hn::Load(df, lanesState.b);
        a = hn::Load(df, lanesState.a), tr = hn::Load(df, lanesState.tr), cr = hn::Load(df, lanesState.cr);
        cg = hn::Load(df, lanesState.cg), cb = hn::Load(df, lanesState.cb), j = hn::Load(di, lanesState.j);
        endOfLayer = hn::Load(di, lanesState.end);
      }
    }
    // A lane runs while it has samples left, is not opaque and needs no redo.
    const MF samplesLeft = hn::RebindMask(df, hn::Gt(len, j));
    running = hn::And(running, samplesLeft);
    running = hn::AndNot(hn::Ge(a, stop), running);
    running = hn::AndNot(redo, running);
    if (hn::AllFalse(df, running)) break;
    // Where lanes read does not depend on what they accumulated (without
    // pre-integration): every lane with samples left steps on, whether it
    // still runs or not, and reads inside its run; only what it adds is
    // masked. Addresses masked by `running` (itself from the opacity of the
    // sample before) made each iteration wait on the last one's loads.
    const VI sampleAt = Segments ? j : hn::Max(hn::Min(j, hn::Sub(len, one_i)), hn::Zero(di));
    const VF jf = hn::ConvertTo(df, sampleAt);
    VF ux = hn::MulAdd(jf, dux, ux0), uy = hn::MulAdd(jf, duy, uy0), uz = hn::MulAdd(jf, duz, uz0);
    VF fx = hn::Floor(ux), fy = hn::Floor(uy), fz = hn::Floor(uz);
    VI ix = ToIndex(fx), iy = ToIndex(fy), iz = ToIndex(fz);
    MF sampling = running;
    const MF reading = Segments ? running : hn::FirstN(df, n);  // lanes whose cells are loaded
    MF skipping = hn::FirstN(df, 0);
    [[maybe_unused]] VI flags = hn::Zero(di);
    if (c.empty) {
      // The lane's block (always one of the grid's); empty ones are jumped over, lane by lane.
      const VI bx = BlockOf(ix, c.blocks[0]), by = BlockOf(iy, c.blocks[1]), bz = BlockOf(iz, c.blocks[2]);
      const VI flat = hn::Add(bx, hn::Mul(nbx, hn::Add(by, hn::Mul(nby, bz))));
      const VI safe = Segments ? hn::IfThenElseZero(hn::RebindMask(di, running), flat) : flat;
      flags = hn::And(GatherWords(reading, c.empty, safe), hn::Set(di, 0xff));
      skipping = hn::And(Segments ? running : samplesLeft, hn::RebindMask(df, hn::Gt(hn::And(flags, one_i), hn::Zero(di))));
      if (!hn::AllFalse(df, skipping)) {
        // Samples that surely stay in the leap's cube (its leap gathered
        // here, where lanes skip): min over axes of (face - u) / du, less
        // MacrocellGrid::surelyInside's margin.
        const VI reach = hn::Max(hn::And(GatherWords(skipping, c.leaps, flat), hn::Set(di, 0xff)), one_i);
        VF steps_ = hn::Min(hn::Min(StepsToFace(ux, dux, invX, bx, reach), StepsToFace(uy, duy, invY, by, reach)),
                            StepsToFace(uz, duz, invZ, bz, reach));
        steps_ = hn::Min(steps_, hn::Set(df, 1e9f));
        steps_ = hn::Max(hn::Ceil(hn::Sub(steps_, hn::MulAdd(steps_, hn::Set(df, 1e-6f), hn::Set(df, 1e-3f)))), one);
        if constexpr (Segments) {
          // Steps with both ends surely in the leap's cube are skipped; the
          // last sample inside becomes a new front (its step may leave it).
          const MF jumping = hn::And(skipping, hn::Ge(steps_, hn::Set(df, 2.0f)));
          j = hn::IfThenElse(hn::RebindMask(di, jumping), hn::Add(j, ToIndex(hn::Sub(steps_, one))), j);
          needFront = hn::Or(needFront, jumping);
          sampling = hn::AndNot(jumping, running);
          // A step that may leave the block is skipped too where its back
          // end lies in an empty block of the same transparent run
          // (MacrocellGrid::oneEmptyRun): its table entry is zero.
          const MF atFace = hn::AndNot(jumping, skipping);
          if (!hn::AllFalse(df, atFace)) {
            VF endX, endY, endZ;
            endAt(hn::Add(jf, one), endX, endY, endZ);
            const VI nx = BlockOf(ToIndex(hn::Floor(endX)), c.blocks[0]);
            const VI ny = BlockOf(ToIndex(hn::Floor(endY)), c.blocks[1]);
            const VI nz = BlockOf(ToIndex(hn::Floor(endZ)), c.blocks[2]);
            const VI nextFlat = hn::Add(nx, hn::Mul(nbx, hn::Add(ny, hn::Mul(nby, nz))));
            const VI next = hn::And(GatherWords(atFace, c.empty, nextFlat), hn::Set(di, 0xff));
            // One numbered run, or still the same block (as the scalar loop tests it).
            const auto numbered = hn::Gt(hn::ShiftRight<MacrocellGrid::kLevelShift>(flags), hn::Zero(di));
            const auto sameRun = hn::And(hn::Eq(next, flags), hn::Or(numbered, hn::Eq(nextFlat, flat)));
            const MF quiet = hn::And(atFace, hn::RebindMask(df, sameRun));
            j = hn::IfThenElse(hn::RebindMask(di, quiet), hn::Add(j, one_i), j);
            needFront = hn::Or(needFront, quiet);
            sampling = hn::AndNot(quiet, sampling);
          }
        } else {
          j = hn::IfThenElse(hn::RebindMask(di, skipping), hn::Min(hn::Add(j, ToIndex(steps_)), len), j);
          sampling = hn::AndNot(skipping, running);
        }
        if (hn::AllFalse(df, sampling)) continue;
      }
    }
    [[maybe_unused]] VI stride = one_i, stepLevel = hn::Zero(di);
    if constexpr (Budget) {
      // min(2^level, the largest power of two dividing k (at most 8), the
      // largest power of two within the run), and that step's table; the
      // sample stands at the step's middle (budgetSamplePosition).
      const VI k = hn::Or(hn::Add(phase, j), hn::Set(di, 1 << kMaxStepLevel));
      const VI lowest = hn::And(k, hn::Neg(k));
      const VI cap = one_i << hn::ShiftRight<MacrocellGrid::kLevelShift>(flags);
      const VI exponentBits = hn::Set(di, 0x7F800000);
      const VI fits = hn::ConvertTo(di, hn::BitCast(df, hn::And(hn::BitCast(di, hn::ConvertTo(df, hn::Sub(len, j))),
                                                                    exponentBits)));
      stride = hn::Min(hn::Min(lowest, cap), fits);
      stepLevel = hn::Sub(hn::ShiftRight<23>(hn::BitCast(di, hn::ConvertTo(df, stride))), hn::Set(di, 127));
      const VF jm = hn::ConvertTo(df, hn::Min(hn::Add(sampleAt, hn::ShiftRight<1>(stride)), hn::Max(hn::Sub(len, one_i), hn::Zero(di))));
      ux = hn::MulAdd(jm, dux, ux0), uy = hn::MulAdd(jm, duy, uy0), uz = hn::MulAdd(jm, duz, uz0);
      fx = hn::Floor(ux), fy = hn::Floor(uy), fz = hn::Floor(uz);
      ix = ToIndex(fx), iy = ToIndex(fy), iz = ToIndex(fz);
    }
    if constexpr (Segments) {
      // Lanes holding a front read their step's back end, one sample on.
      endAt(hn::IfThenElse(needFront, jf, hn::Add(jf, one)), ux, uy, uz);
      fx = hn::Floor(ux), fy = hn::Floor(uy), fz = hn::Floor(uz);
      ix = ToIndex(fx), iy = ToIndex(fy), iz = ToIndex(fz);
    }
    const MF loading = Segments ? sampling : reading;
    // Trilinear from gathers (ghost cells make every index valid).
    const VF wx = hn::Sub(ux, fx), wy = hn::Sub(uy, fy), wz = hn::Sub(uz, fz);
    const VI cell = hn::Add(ix, hn::Add(hn::Mul(iy, sy), hn::Mul(iz, sz)));
    const VI base = Segments ? hn::IfThenElseZero(hn::RebindMask(di, loading), cell) : cell;
    VF c000, c100, c010, c110, c001, c101, c011, c111;
    if constexpr (Bytes) {
#if KILN_LANE_LOADS
      // Each lane's x-pairs of the four rows, two bytes each, put together
      // as two words per lane: (y0, y1) at z0 and at z1.
      HWY_ALIGN std::int32_t at[kMaxPacketLanes], nearRows[kMaxPacketLanes], farRows[kMaxPacketLanes];
      hn::Store(base, di, at);
      const auto* cells = static_cast<const std::uint8_t*>(c.values);
      const std::int32_t rowY = c.strideY, rowZ = c.strideZ;
      const auto pair = [](const std::uint8_t* p) {
        std::uint16_t v;
        std::memcpy(&v, p, 2);
        return static_cast<std::uint32_t>(v);
      };
      for (std::size_t l = 0; l < n; ++l) {
        const std::uint8_t* p = cells + at[l];
        nearRows[l] = static_cast<std::int32_t>(pair(p) | pair(p + rowY) << 16);
        farRows[l] = static_cast<std::int32_t>(pair(p + rowZ) | pair(p + rowZ + rowY) << 16);
      }
      const auto unpack = [&](const std::int32_t* words, VF& x0y0, VF& x1y0, VF& x0y1, VF& x1y1) {
        const auto w = hn::BitCast(DU(), hn::Load(di, words));
        const auto byte = hn::Set(DU(), 0xffu);
        const auto toFloat = [&](auto bits) { return hn::ConvertTo(df, hn::BitCast(di, hn::And(bits, byte))); };
        x0y0 = toFloat(w), x1y0 = toFloat(hn::ShiftRight<8>(w)), x0y1 = toFloat(hn::ShiftRight<16>(w));
        x1y1 = toFloat(hn::ShiftRight<24>(w));
      };
      unpack(nearRows, c000, c100, c010, c110);
      unpack(farRows, c001, c101, c011, c111);
#else
      // A 4-byte gather brings both x-neighbours of a row: 4 gathers, not 8.
      CellPair(c, loading, base, c000, c100);
      CellPair(c, loading, hn::Add(base, sy), c010, c110);
      CellPair(c, loading, hn::Add(base, sz), c001, c101);
      CellPair(c, loading, hn::Add(base, syz), c011, c111);
#endif
    } else {
      const float* v = static_cast<const float*>(c.values);
#if KILN_LANE_LOADS
      // Each lane's x-pairs of two rows make 4 floats: [c0y0 c1y0 c0y1 c1y1] per z.
      HWY_ALIGN std::int32_t at[kMaxPacketLanes];
      hn::Store(base, di, at);
      const hn::Full64<float> d2;
      const std::int32_t rowY = c.strideY, rowZ = c.strideZ;
      const auto pairs = [&](std::int32_t offset) {
        return [&, offset](std::size_t lane) {
          const float* p = v + at[lane] + offset;
          return hn::Combine(hn::Full128<float>(), hn::LoadU(d2, p + rowY), hn::LoadU(d2, p));
        };
      };
      TransposeLanes(pairs(0), c000, c100, c010, c110);
      TransposeLanes(pairs(rowZ), c001, c101, c011, c111);
#else
      c000 = GatherFloats(loading, v, base), c100 = GatherFloats(loading, v, hn::Add(base, one_i));
      c010 = GatherFloats(loading, v, hn::Add(base, sy));
      c110 = GatherFloats(loading, v, hn::Add(base, hn::Add(sy, one_i)));
      c001 = GatherFloats(loading, v, hn::Add(base, sz));
      c101 = GatherFloats(loading, v, hn::Add(base, hn::Add(sz, one_i)));
      c011 = GatherFloats(loading, v, hn::Add(base, syz));
      c111 = GatherFloats(loading, v, hn::Add(base, hn::Add(syz, one_i)));
#endif
    }
    const VF value = Lerp(Lerp(Lerp(c000, c100, wx), Lerp(c010, c110, wx), wy),
                          Lerp(Lerp(c001, c101, wx), Lerp(c011, c111, wx), wy), wz);
    // Non-finite values go to the scalar loop (its careful path).
    const MF finite = hn::Eq(hn::Sub(value, value), zero);
    redo = hn::Or(redo, hn::AndNot(finite, sampling));
    sampling = hn::And(sampling, finite);
    if constexpr (Segments) {
      const VF segmentPos = hn::Min(hn::Max(hn::MulAdd(value, hn::Set(df, c.segmentScale), hn::Set(df, c.segmentOffset)), zero),
                                    hn::Set(df, static_cast<float>(PreIntegrationTable::kEntries - 1)));
      const MF fronting = hn::And(sampling, needFront);
      const MF stepping = hn::AndNot(needFront, sampling);
      front = hn::IfThenElse(fronting, segmentPos, front);
      needFront = hn::AndNot(fronting, needFront);
      count += hn::CountTrue(df, sampling);
      if (hn::AllFalse(df, stepping)) continue;
      const auto stepI = hn::RebindMask(di, stepping);
      // Bilinear in the table, as PreIntegrationTable::at.
      const VF lastBin = hn::Set(df, static_cast<float>(PreIntegrationTable::kEntries - 2));
      const VF f0 = hn::Min(hn::Floor(front), lastBin), b0 = hn::Min(hn::Floor(segmentPos), lastBin);
      // Steps whose four entries lie in one clear run add exact zeros, as
      // their entries would: not looked up (most of a narrow band's steps;
      // the table is mostly out of cache).
      const VF lo = hn::Min(f0, b0), hi = hn::Add(hn::Max(f0, b0), one);
      MF lookup = stepping;
      for (int k = 0; k < c.clearRuns; ++k)
        lookup = hn::AndNot(hn::And(hn::Ge(lo, hn::Set(df, c.clearFrom[k])), hn::Le(hi, hn::Set(df, c.clearTo[k]))), lookup);
      VF sr = zero, sg = zero, sb = zero, sa = zero;
      if (!hn::AllFalse(df, lookup)) {
        const VF wf = hn::Sub(front, f0), wb = hn::Sub(segmentPos, b0);
        const VI e00 = hn::ShiftLeft<2>(hn::IfThenElseZero(
            hn::RebindMask(di, lookup), hn::Add(hn::Mul(ToIndex(f0), hn::Set(di, PreIntegrationTable::kEntries)), ToIndex(b0))));
        const VI e01 = hn::Add(e00, hn::Set(di, 4)), e10 = hn::Add(e00, hn::Set(di, 4 * PreIntegrationTable::kEntries));
        const VI e11 = hn::Add(e10, hn::Set(di, 4));
        VF q00[4], q01[4], q10[4], q11[4];  // the four entries' RGBA
        LoadEntries(lookup, c.segments, e00, q00[0], q00[1], q00[2], q00[3]);
        LoadEntries(lookup, c.segments, e01, q01[0], q01[1], q01[2], q01[3]);
        LoadEntries(lookup, c.segments, e10, q10[0], q10[1], q10[2], q10[3]);
        LoadEntries(lookup, c.segments, e11, q11[0], q11[1], q11[2], q11[3]);
        const auto channel = [&](int k) {
          return hn::IfThenElseZero(lookup, Lerp(Lerp(q00[k], q01[k], wb), Lerp(q10[k], q11[k], wb), wf));
        };
        sr = channel(0), sg = channel(1), sb = channel(2), sa = channel(3);
      }
      front = hn::IfThenElse(stepping, segmentPos, front);
      Accumulate<Effect>(stepping, sr, sg, sb, sa, j, tStart, tStep, cue, cueNear, cueScale, r, g, b, a, tr, cr, cg, cb);
      j = hn::IfThenElse(stepI, hn::Add(j, one_i), j);
      continue;
    }
    // Every lane with samples left and no jump steps on (see `sampleAt`).
    const auto stepMask = hn::RebindMask(di, hn::AndNot(skipping, samplesLeft));
    const VF pos = hn::Min(hn::Max(hn::MulAdd(value, scale, offset), zero), tableLast);
    if constexpr (Effect == PacketEffect::MaximumIntensity) {  // the brightest value, in [0, 1]
      brightest = hn::IfThenElse(sampling, hn::Max(brightest, hn::Div(pos, tableLast)), brightest);
      j = hn::IfThenElse(stepMask, hn::Add(j, one_i), j);
      count += hn::CountTrue(df, sampling);
      continue;
    }
    // Classify: the nearest entry of the premultiplied, step-corrected table.
    VI tablePos = ToIndex(hn::Add(pos, half));
    if constexpr (Budget) tablePos = hn::Add(tablePos, hn::Mul(stepLevel, hn::Set(di, c.tableLast + 1)));
    // (A lane that jumped or has no samples left has no step level: its entry is 0.)
    const VI entry = hn::ShiftLeft<2>(hn::IfThenElseZero(hn::And(stepMask, hn::RebindMask(di, finite)), tablePos));
    VF sr, sg, sb, sa;
    LoadEntries(reading, c.table, entry, sr, sg, sb, sa);
    // A budgeted step is faded by the depth of its sample, its middle.
    const VI sampleJ = Budget ? hn::Add(j, hn::ShiftRight<1>(stride)) : j;
    Accumulate<Effect>(sampling, sr, sg, sb, sa, sampleJ, tStart, tStep, cue, cueNear, cueScale, r, g, b, a, tr, cr, cg,
                       cb);
    j = hn::IfThenElse(stepMask, hn::Add(j, Budget ? stride : one_i), j);
    count += hn::CountTrue(df, sampling);
  }
  HWY_ALIGN float rr[kMaxPacketLanes], gg[kMaxPacketLanes], bb[kMaxPacketLanes], aa[kMaxPacketLanes];
  if constexpr (Layered) {
    // Every lane's layers were given out as it crossed them.
  } else if constexpr (Effect == PacketEffect::MaximumIntensity) {  // grey, premultiplied; nothing sampled: transparent
    hn::Store(brightest, df, aa);
    for (std::size_t l = 0; l < n; ++l) {
      const float m = std::max(aa[l], 0.0f);
      out[l] = {m, m, m, m};
    }
  } else {
    a = hn::IfThenElse(hn::Ge(a, stop), one, a);  // a terminated ray is opaque (see terminated() in ray_march.h)
    hn::Store(r, df, rr), hn::Store(g, df, gg), hn::Store(b, df, bb), hn::Store(a, df, aa);
    for (std::size_t l = 0; l < n; ++l) out[l] = {rr[l], gg[l], bb[l], aa[l]};
  }
  taken += count;
  std::uint8_t bits[(kMaxPacketLanes + 7) / 8 + 8] = {};
  hn::StoreMaskBits(df, redo, bits);
  std::uint64_t mask = 0;
  std::memcpy(&mask, bits, 8);
  return n >= 64 ? mask : mask & ((std::uint64_t{1} << n) - 1);
}

std::uint64_t MarchPacketImpl(const PacketContext& c, const PacketLane* lanes, PremultipliedRgba* out,
                              std::uint64_t& taken) {
  // Depth cueing and maximum intensity are instantiations of their own: the
  // plain view's kernel has neither; pre-integrated views (plain or
  // depth-cued) have their own.
  if (c.segments && c.effect != PacketEffect::MaximumIntensity) {
    if (c.effect == PacketEffect::DepthCue)
      return c.bytes ? March<true, PacketEffect::DepthCue, false, true>(c, lanes, out, taken)
                     : March<false, PacketEffect::DepthCue, false, true>(c, lanes, out, taken);
    return c.bytes ? March<true, PacketEffect::Plain, false, true>(c, lanes, out, taken)
                   : March<false, PacketEffect::Plain, false, true>(c, lanes, out, taken);
  }
  if (c.stepLevels > 0 && c.effect != PacketEffect::MaximumIntensity) {  // error-budget steps
    if (c.effect == PacketEffect::DepthCue)
      return c.bytes ? March<true, PacketEffect::DepthCue, false, false, true>(c, lanes, out, taken)
                     : March<false, PacketEffect::DepthCue, false, false, true>(c, lanes, out, taken);
    return c.bytes ? March<true, PacketEffect::Plain, false, false, true>(c, lanes, out, taken)
                   : March<false, PacketEffect::Plain, false, false, true>(c, lanes, out, taken);
  }
  switch (c.effect) {
    case PacketEffect::DepthCue:
      return c.bytes ? March<true, PacketEffect::DepthCue>(c, lanes, out, taken)
                     : March<false, PacketEffect::DepthCue>(c, lanes, out, taken);
    case PacketEffect::MaximumIntensity:
      return c.bytes ? March<true, PacketEffect::MaximumIntensity>(c, lanes, out, taken)
                     : March<false, PacketEffect::MaximumIntensity>(c, lanes, out, taken);
    case PacketEffect::Plain: break;
  }
  return c.bytes ? March<true, PacketEffect::Plain>(c, lanes, out, taken)
                 : March<false, PacketEffect::Plain>(c, lanes, out, taken);
}

// Plain and depth-cued views (maximum intensity has no layers to split).
std::uint64_t MarchLayersImpl(const PacketContext& c, const PacketLane* lanes, int layers, PremultipliedRgba* out,
                              std::uint64_t& taken) {
  if (c.effect == PacketEffect::DepthCue)
    return c.bytes ? March<true, PacketEffect::DepthCue, true>(c, lanes, out, taken, layers)
                   : March<false, PacketEffect::DepthCue, true>(c, lanes, out, taken, layers);
  return c.bytes ? March<true, PacketEffect::Plain, true>(c, lanes, out, taken, layers)
                 : March<false, PacketEffect::Plain, true>(c, lanes, out, taken, layers);
}

int LanesImpl() {
#if HWY_TARGET == HWY_EMU128 || HWY_TARGET == HWY_SCALAR
  return 0;
#else
  return static_cast<int>(hn::Lanes(DF()));
#endif
}

std::int64_t TargetImpl() { return HWY_TARGET; }

}  // namespace HWY_NAMESPACE
}  // namespace kiln::render::raycast
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
#include <cstdlib>
#include <mutex>

namespace kiln::render::raycast {

HWY_EXPORT(MarchPacketImpl);
HWY_EXPORT(MarchLayersImpl);
HWY_EXPORT(LanesImpl);
HWY_EXPORT(TargetImpl);

namespace {

// KILN_PACKET_TARGET=AVX2 (a Highway target name) pins the kernels, once.
void applyEnvironment() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (const char* name = std::getenv("KILN_PACKET_TARGET"); name && *name) usePacketTarget(name);
  });
}

}  // namespace

int packetLanes() {
  applyEnvironment();
  return HWY_DYNAMIC_DISPATCH(LanesImpl)();
}

std::string packetTargetName() {
  applyEnvironment();
  return hwy::TargetName(HWY_DYNAMIC_DISPATCH(TargetImpl)());
}

std::uint64_t marchPacket(const PacketContext& context, const PacketLane* lanes, PremultipliedRgba* out,
                          std::uint64_t& taken) {
  return HWY_DYNAMIC_DISPATCH(MarchPacketImpl)(context, lanes, out, taken);
}

std::uint64_t marchPacketLayers(const PacketContext& context, const PacketLane* lanes, int layers,
                                PremultipliedRgba* out, std::uint64_t& taken) {
  return HWY_DYNAMIC_DISPATCH(MarchLayersImpl)(context, lanes, layers, out, taken);
}

std::vector<std::string> packetTargets() {
  std::vector<std::string> names;
  for (std::int64_t target : hwy::SupportedAndGeneratedTargets())
    if (target != HWY_EMU128 && target != HWY_SCALAR) names.push_back(hwy::TargetName(target));
  return names;
}

bool usePacketTarget(std::string_view name) {
  hwy::SetSupportedTargetsForTest(0);
  if (name.empty()) return true;
  // "SCALAR" (or "EMU128") pins the kernels to the emulated target: no packets.
  for (std::int64_t target : hwy::SupportedAndGeneratedTargets())
    if (name == hwy::TargetName(target)) {
      hwy::SetSupportedTargetsForTest(target);
      return true;
    }
  return false;
}

}  // namespace kiln::render::raycast
#endif  // HWY_ONCE
