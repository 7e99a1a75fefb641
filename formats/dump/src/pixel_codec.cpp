// SPDX-License-Identifier: Apache-2.0
#include "pixel_codec.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include <fmt/format.h>
// For ZSTD_c_literalCompressionMode, an "experimental" parameter (there
// since zstd 1.4.5); a zstd that refuses it just compresses literals.
#define ZSTD_STATIC_LINKING_ONLY
#include <zstd.h>
#include <lz4.h>

#include "kiln/core/half.h"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#include <immintrin.h>
#endif

namespace kiln::formats::detail {

std::atomic<bool> gDecodeWithoutAvx2{false};

namespace {

// Visits the stored tiles in storage order: f(x0, x1, y0, y1).
template <class F>
void forEachStoredTile(const PixelRect& rect, int tileSize, const std::vector<bool>& stored, F&& f) {
  const int tilesX = (rect.width() + tileSize - 1) / tileSize;
  for (std::size_t t = 0; t < stored.size(); ++t) {
    if (!stored[t]) continue;
    const int tx = static_cast<int>(t) % tilesX, ty = static_cast<int>(t) / tilesX;
    const int x0 = rect.x0 + tx * tileSize, y0 = rect.y0 + ty * tileSize;
    f(x0, std::min(x0 + tileSize, rect.x1), y0, std::min(y0 + tileSize, rect.y1));
  }
}

// Visits the rows of the stored tiles (or, with `which` false, of the
// dropped ones) in storage order: f(x0, x1, y).
template <class F>
void forEachTileRow(const PixelRect& rect, int tileSize, const std::vector<bool>& stored, bool which, F&& f) {
  const int tilesX = (rect.width() + tileSize - 1) / tileSize;
  for (std::size_t t = 0; t < stored.size(); ++t) {
    if (stored[t] != which) continue;
    const int tx = static_cast<int>(t) % tilesX, ty = static_cast<int>(t) / tilesX;
    const int x0 = rect.x0 + tx * tileSize, y0 = rect.y0 + ty * tileSize;
    const int x1 = std::min(x0 + tileSize, rect.x1), y1 = std::min(y0 + tileSize, rect.y1);
    for (int y = y0; y < y1; ++y) f(x0, x1, y);
  }
}

template <class Word, PixelPrecision precision>
inline Word quantize(float v) {
  if (!std::isfinite(v)) v = 0.0f;
  switch (precision) {
    // v >= 0 after the clamp, so adding 0.5 and truncating rounds to nearest.
    case PixelPrecision::U8: return static_cast<Word>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
    case PixelPrecision::U16: return static_cast<Word>(std::clamp(v, 0.0f, 1.0f) * 65535.0f + 0.5f);
    case PixelPrecision::F16: return static_cast<Word>(halfFromFloat(v));
    case PixelPrecision::F32: {
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      return static_cast<Word>(bits);
    }
  }
  return 0;
}

// Half floats in bulk: F16C converts 8 at a time where the CPU has it
// (checked once at run time), else the portable scalar conversion.
#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("f16c,avx"))) void halvesF16c(const float* in, std::uint16_t* out, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    __m256 v = _mm256_loadu_ps(in + i);
    // NaN and infinities become 0, as in the scalar path (|v| < inf is false for both).
    const __m256 magnitude = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), v);
    v = _mm256_and_ps(v, _mm256_cmp_ps(magnitude, _mm256_set1_ps(std::numeric_limits<float>::infinity()), _CMP_LT_OQ));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm256_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT));
  }
  for (; i < n; ++i) out[i] = quantize<std::uint16_t, PixelPrecision::F16>(in[i]);
}
#endif

#if defined(__x86_64__) || defined(__i386__)
// CPUID leaf 1: AVX (ecx 28), F16C (ecx 29), and the OS saving AVX state
// (OSXSAVE, ecx 27, then XCR0 bits 1-2). Written out because
// __builtin_cpu_supports("f16c") is GCC-only.
bool cpuHasF16c() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!__get_cpuid(1, &eax, &ebx, &ecx, &edx)) return false;
  const bool avx = (ecx >> 28) & 1u, f16c = (ecx >> 29) & 1u, osxsave = (ecx >> 27) & 1u;
  if (!(avx && f16c && osxsave)) return false;
  unsigned lo = 0, hi = 0;
  __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
  return (lo & 6u) == 6u;
}

// AVX2: CPUID leaf 7, ebx bit 5, on top of AVX's checks.
bool cpuHasAvx2() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  if (!cpuHasF16c() || !__get_cpuid_count(7, 0, &eax, &ebx, &ecx, &edx)) return false;
  return (ebx >> 5) & 1u;
}
#endif

void halves(const float* in, std::uint16_t* out, std::size_t n) {
#if defined(__x86_64__) || defined(__i386__)
  static const bool f16c = cpuHasF16c();
  if (f16c) return halvesF16c(in, out, n);
#endif
  for (std::size_t i = 0; i < n; ++i) out[i] = quantize<std::uint16_t, PixelPrecision::F16>(in[i]);
}

// zstd contexts are costly to create; each thread keeps one of each.
ZSTD_CCtx* compressContext() {
  thread_local std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> context(ZSTD_createCCtx(), ZSTD_freeCCtx);
  return context.get();
}

// One zstd frame of the planes. Words of two bytes and more have low bytes
// near noise, which Huffman coding shrinks little and slows to decode: at
// the fast levels (below 3) their literals are stored raw, as zstd's
// negative levels store them. Measured at level 1 (f16): decode of jobs
// plan's partial (`kiln jobs plan --measure`) ~1000 -> 1150-1220 MB/s,
// encode (bench_dump) 1.12x; the reference scene's partials 11 % larger,
// the demo's dumps 6-8 %, which finish 1.15x faster (bench_finish_files.py
// --baseline). One-byte words
// lose 30 % in size and gain nothing, so they keep Huffman. Any zstd
// decoder reads either.
std::size_t compressPlanes(std::span<const std::byte> raw, int level, std::size_t wordBytes, std::span<std::byte> packed) {
  ZSTD_CCtx* c = compressContext();
  ZSTD_CCtx_reset(c, ZSTD_reset_session_and_parameters);
  ZSTD_CCtx_setParameter(c, ZSTD_c_compressionLevel, level);
#if ZSTD_VERSION_NUMBER >= 10501
  constexpr int kRawLiterals = ZSTD_ps_disable;
#else
  constexpr int kRawLiterals = ZSTD_lcm_uncompressed;  // its name before zstd 1.5.1
#endif
  if (wordBytes > 1 && level > 0 && level < 3)
    (void)ZSTD_CCtx_setParameter(c, ZSTD_c_literalCompressionMode, kRawLiterals);
  return ZSTD_compress2(c, packed.data(), packed.size(), raw.data(), raw.size());
}

// LZ4's block format: the record's raw length R bounds the output, so the
// frame format's own headers and checksums (the record has a hash) are not
// needed. The fast mode at its default acceleration: LZ4's high-compression
// levels are 8-10x slower to encode for 2-3 % smaller files, too slow for a
// solver's thread.
// `raw` is at most LZ4_MAX_INPUT_SIZE and `packed` LZ4_compressBound(raw) (encodeAs checks).
std::size_t compressPlanesLz4(std::span<const std::byte> raw, std::span<std::byte> packed) {
  const int n = LZ4_compress_default(reinterpret_cast<const char*>(raw.data()), reinterpret_cast<char*>(packed.data()),
                                     static_cast<int>(raw.size()), static_cast<int>(packed.size()));
  return n > 0 ? static_cast<std::size_t>(n) : 0;
}

ZSTD_DCtx* decompressContext() {
  thread_local std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> context(ZSTD_createDCtx(), ZSTD_freeDCtx);
  return context.get();
}

// Stored words to floats, for one tile row of RGBA. (f16 on an F16C CPU
// takes the one-pass decode, unshuffleTileHalves, instead.)
template <class Word, PixelPrecision precision>
void toFloats(const Word* in, float* out, std::size_t n) {
  if constexpr (precision == PixelPrecision::F16) {
    for (std::size_t i = 0; i < n; ++i) out[i] = floatFromHalf(in[i]);
  } else if constexpr (precision == PixelPrecision::F32) {
    std::memcpy(out, in, n * sizeof(float));
  } else {
    // A division, not a reciprocal's product: the same floats the encoder's
    // quantization round-trips to.
    constexpr float levels = static_cast<float>(std::numeric_limits<Word>::max());
    for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<float>(in[i]) / levels;
  }
}

// An all-ones exponent: infinity or NaN, which the encoder never writes.
template <class Word, PixelPrecision precision>
constexpr bool nonFinite(Word w) {
  if constexpr (precision == PixelPrecision::F16) return (w & 0x7c00u) == 0x7c00u;
  else if constexpr (precision == PixelPrecision::F32) return (w & 0x7f800000u) == 0x7f800000u;
  else return false;
}

#if defined(__SSE2__)
// One plane's eight 2-byte words from its low and high byte planes, the
// deltas summed in three shift-adds plus the carry (the running sum before
// them, in every word); carry becomes the last word, everywhere.
inline __m128i sumDeltas8(const std::uint8_t* plane, std::size_t words, __m128i& carry) {
  const __m128i lo = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(plane));
  const __m128i hi = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(plane + words));
  __m128i d = _mm_unpacklo_epi8(lo, hi);  // eight little-endian words
  d = _mm_add_epi16(d, _mm_slli_si128(d, 2));
  d = _mm_add_epi16(d, _mm_slli_si128(d, 4));
  d = _mm_add_epi16(d, _mm_slli_si128(d, 8));
  d = _mm_add_epi16(d, carry);
  carry = _mm_shuffle_epi32(_mm_shufflehi_epi16(d, 0xff), 0xff);
  return d;
}

// Four planes' eight words as RGBA pixels: q[k] holds pixels 2k and 2k + 1.
inline void interleavePlanes(const __m128i v[4], __m128i q[4]) {
  const __m128i rgLo = _mm_unpacklo_epi16(v[0], v[1]), rgHi = _mm_unpackhi_epi16(v[0], v[1]);
  const __m128i baLo = _mm_unpacklo_epi16(v[2], v[3]), baHi = _mm_unpackhi_epi16(v[2], v[3]);
  q[0] = _mm_unpacklo_epi32(rgLo, baLo), q[1] = _mm_unpackhi_epi32(rgLo, baLo);
  q[2] = _mm_unpacklo_epi32(rgHi, baHi), q[3] = _mm_unpackhi_epi32(rgHi, baHi);
}
#endif

#if defined(__SSE2__)
// The 2-byte words' planes (f16, u16) eight pixels at a time with SSE2 (part
// of every x86-64): each plane's deltas summed in three shift-adds plus the
// carry, the four planes transposed into RGBA. Returns the pixels done
// (a multiple of 8); value[] holds each plane's running sum.
template <PixelPrecision precision>
std::size_t unshuffleWords16(const std::uint8_t* bytes, std::size_t count, std::uint16_t* rgba, std::uint16_t* value,
                             bool& bad) {
  const std::size_t words = count * 4, blocks = count / 8 * 8;
  __m128i carry[4], badMask = _mm_setzero_si128();
  for (int c = 0; c < 4; ++c) carry[c] = _mm_setzero_si128();
  const __m128i exponent = _mm_set1_epi16(0x7c00);
  for (std::size_t i = 0; i < blocks; i += 8) {
    __m128i v[4], q[4];
    for (std::size_t c = 0; c < 4; ++c) {
      v[c] = sumDeltas8(bytes + c * count + i, words, carry[c]);
      if constexpr (precision == PixelPrecision::F16)
        badMask = _mm_or_si128(badMask, _mm_cmpeq_epi16(_mm_and_si128(v[c], exponent), exponent));
    }
    interleavePlanes(v, q);
    auto* out = reinterpret_cast<__m128i*>(rgba + 4 * i);
    for (int k = 0; k < 4; ++k) _mm_storeu_si128(out + k, q[k]);
  }
  for (int c = 0; c < 4; ++c) value[c] = static_cast<std::uint16_t>(_mm_cvtsi128_si32(carry[c]) & 0xffff);
  bad = bad || _mm_movemask_epi8(badMask) != 0;
  return blocks;
}
#endif

#if defined(__x86_64__) || defined(__i386__)
// The f16 planes straight to floats, a stored tile at a time: `rows` rows of
// n pixels from pixel `first` of the `count` stored, row r going to
// out + r * stride. The SSE2 steps above, then F16C, so the words never go
// through memory; value[] carries each plane's running sum from tile to
// tile, `bad` collects non-finite words.

// Eight pixels; carry[] holds each plane's running sum in every word.
__attribute__((target("f16c,avx"), always_inline)) inline void halvesBlock8(const std::uint8_t* bytes, std::size_t count,
                                                                           std::size_t at, float* o, __m128i carry[4],
                                                                           __m128i& badMask) {
  const std::size_t words = count * 4;
  const __m128i exponent = _mm_set1_epi16(0x7c00);
  __m128i v[4], q[4];
  for (std::size_t c = 0; c < 4; ++c) {
    v[c] = sumDeltas8(bytes + c * count + at, words, carry[c]);
    badMask = _mm_or_si128(badMask, _mm_cmpeq_epi16(_mm_and_si128(v[c], exponent), exponent));
  }
  interleavePlanes(v, q);
  for (int k = 0; k < 4; ++k) _mm256_storeu_ps(o + 8 * k, _mm256_cvtph_ps(q[k]));
}

// The last pixels of a row, one at a time.
__attribute__((target("f16c,avx"), always_inline)) inline void halvesTail(const std::uint8_t* bytes, std::size_t count,
                                                                         std::size_t at, std::size_t n, float* o,
                                                                         __m128i carry[4], bool& bad) {
  const std::size_t words = count * 4;
  for (std::size_t c = 0; c < 4; ++c) {
    auto value = static_cast<std::uint16_t>(_mm_cvtsi128_si32(carry[c]) & 0xffff);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* plane = bytes + c * count + at + i;
      value = static_cast<std::uint16_t>(value + (plane[0] | (plane[words] << 8)));
      o[4 * i + c] = floatFromHalf(value);
      bad |= nonFinite<std::uint16_t, PixelPrecision::F16>(value);
    }
    carry[c] = _mm_set1_epi16(static_cast<short>(value));
  }
}

__attribute__((target("f16c,avx"))) void unshuffleTileHalves(const std::uint8_t* bytes, std::size_t count,
                                                             std::size_t first, std::size_t n, std::size_t rows,
                                                             float* out, std::size_t stride, std::uint16_t value[4],
                                                             bool& bad) {
  __m128i carry[4], badMask = _mm_setzero_si128();
  for (int c = 0; c < 4; ++c) carry[c] = _mm_set1_epi16(static_cast<short>(value[c]));
  for (std::size_t r = 0; r < rows; ++r, first += n, out += stride) {
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) halvesBlock8(bytes, count, first + i, out + 4 * i, carry, badMask);
    halvesTail(bytes, count, first + i, n - i, out + 4 * i, carry, bad);
  }
  for (int c = 0; c < 4; ++c) value[c] = static_cast<std::uint16_t>(_mm_cvtsi128_si32(carry[c]) & 0xffff);
  bad = bad || _mm_movemask_epi8(badMask) != 0;
}

// The same, sixteen pixels at a time with AVX2: each 128-bit lane sums its
// 8 words as above, then lane 1 adds lane 0's last.
__attribute__((target("avx2,f16c"))) void unshuffleTileHalvesAvx2(const std::uint8_t* bytes, std::size_t count,
                                                                  std::size_t first, std::size_t n, std::size_t rows,
                                                                  float* out, std::size_t stride,
                                                                  std::uint16_t value[4], bool& bad) {
  const std::size_t words = count * 4;
  __m256i carry[4], badMask = _mm256_setzero_si256();
  __m128i badMask8 = _mm_setzero_si128();
  for (int c = 0; c < 4; ++c) carry[c] = _mm256_set1_epi16(static_cast<short>(value[c]));
  const __m256i exponent = _mm256_set1_epi16(0x7c00);
  for (std::size_t r = 0; r < rows; ++r, first += n, out += stride) {
    std::size_t i = 0;
    for (; i + 16 <= n; i += 16) {
      __m256i v[4];
      for (std::size_t c = 0; c < 4; ++c) {
        const std::uint8_t* plane = bytes + c * count + first + i;
        const __m128i lo = _mm_loadu_si128(reinterpret_cast<const __m128i*>(plane));
        const __m128i hi = _mm_loadu_si128(reinterpret_cast<const __m128i*>(plane + words));
        __m256i d = _mm256_set_m128i(_mm_unpackhi_epi8(lo, hi), _mm_unpacklo_epi8(lo, hi));
        d = _mm256_add_epi16(d, _mm256_slli_si256(d, 2));
        d = _mm256_add_epi16(d, _mm256_slli_si256(d, 4));
        d = _mm256_add_epi16(d, _mm256_slli_si256(d, 8));
        const __m256i laneLast = _mm256_shuffle_epi32(_mm256_shufflehi_epi16(d, 0xff), 0xff);
        d = _mm256_add_epi16(d, _mm256_permute2x128_si256(laneLast, laneLast, 0x08));  // lane 1 += lane 0's last
        d = _mm256_add_epi16(d, carry[c]);
        const __m256i last = _mm256_shuffle_epi32(_mm256_shufflehi_epi16(d, 0xff), 0xff);
        carry[c] = _mm256_permute2x128_si256(last, last, 0x11);  // word 15, everywhere
        badMask = _mm256_or_si256(badMask, _mm256_cmpeq_epi16(_mm256_and_si256(d, exponent), exponent));
        v[c] = d;
      }
      // Per lane as in the 8-pixel step: lane 0 holds pixels 0-7, lane 1 pixels 8-15.
      const __m256i rgLo = _mm256_unpacklo_epi16(v[0], v[1]), rgHi = _mm256_unpackhi_epi16(v[0], v[1]);
      const __m256i baLo = _mm256_unpacklo_epi16(v[2], v[3]), baHi = _mm256_unpackhi_epi16(v[2], v[3]);
      const __m256i q[4] = {_mm256_unpacklo_epi32(rgLo, baLo), _mm256_unpackhi_epi32(rgLo, baLo),
                            _mm256_unpacklo_epi32(rgHi, baHi), _mm256_unpackhi_epi32(rgHi, baHi)};
      float* o = out + 4 * i;
      for (int k = 0; k < 4; ++k) {
        _mm256_storeu_ps(o + 8 * k, _mm256_cvtph_ps(_mm256_castsi256_si128(q[k])));
        _mm256_storeu_ps(o + 32 + 8 * k, _mm256_cvtph_ps(_mm256_extracti128_si256(q[k], 1)));
      }
    }
    if (i < n) {  // an edge tile's row: the 8-pixel step and the scalar tail
      __m128i narrow[4];
      for (int c = 0; c < 4; ++c) narrow[c] = _mm256_castsi256_si128(carry[c]);
      if (i + 8 <= n) halvesBlock8(bytes, count, first + i, out + 4 * i, narrow, badMask8), i += 8;
      halvesTail(bytes, count, first + i, n - i, out + 4 * i, narrow, bad);
      for (int c = 0; c < 4; ++c) carry[c] = _mm256_set_m128i(narrow[c], narrow[c]);
    }
  }
  for (int c = 0; c < 4; ++c) value[c] = static_cast<std::uint16_t>(_mm256_extract_epi16(carry[c], 0));
  bad = bad || _mm256_movemask_epi8(badMask) != 0 || _mm_movemask_epi8(badMask8) != 0;
}
#endif

#if defined(__SSE2__)
// The encoder's side of unshuffleWords16: eight pixels of 2-byte words at a
// time, transposed into the four planes, delta-coded and split into low and
// high bytes. Returns the pixels done (a multiple of 8); previous[] carries
// each plane's last word.
std::size_t shuffleWords16(const std::uint16_t* rgba, std::size_t count, std::uint8_t* bytes,
                           std::uint16_t previous[4]) {
  const std::size_t words = count * 4, blocks = count / 8 * 8;
  __m128i last[4];
  for (int c = 0; c < 4; ++c) last[c] = _mm_set1_epi16(static_cast<short>(previous[c]));
  const __m128i low = _mm_set1_epi16(0xff), zero = _mm_setzero_si128();
  for (std::size_t i = 0; i < blocks; i += 8) {
    const auto* in = reinterpret_cast<const __m128i*>(rgba + 4 * i);
    const __m128i q0 = _mm_loadu_si128(in), q1 = _mm_loadu_si128(in + 1);
    const __m128i q2 = _mm_loadu_si128(in + 2), q3 = _mm_loadu_si128(in + 3);
    const __m128i t0 = _mm_unpacklo_epi16(q0, q1), t1 = _mm_unpackhi_epi16(q0, q1);  // r0 r2 g0 g2 .., r1 r3 g1 g3 ..
    const __m128i t2 = _mm_unpacklo_epi16(q2, q3), t3 = _mm_unpackhi_epi16(q2, q3);
    const __m128i u0 = _mm_unpacklo_epi16(t0, t1), u1 = _mm_unpackhi_epi16(t0, t1);  // r0-3 g0-3, b0-3 a0-3
    const __m128i u2 = _mm_unpacklo_epi16(t2, t3), u3 = _mm_unpackhi_epi16(t2, t3);  // r4-7 g4-7, b4-7 a4-7
    const __m128i plane[4] = {_mm_unpacklo_epi64(u0, u2), _mm_unpackhi_epi64(u0, u2), _mm_unpacklo_epi64(u1, u3),
                              _mm_unpackhi_epi64(u1, u3)};
    for (std::size_t c = 0; c < 4; ++c) {
      const __m128i v = plane[c];
      // Each word less the one before it: the block shifted up a word, the last block's word 7 in front.
      const __m128i before = _mm_or_si128(_mm_slli_si128(v, 2), _mm_srli_si128(last[c], 14));
      const __m128i d = _mm_sub_epi16(v, before);
      last[c] = v;
      std::uint8_t* out = bytes + c * count + i;
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out), _mm_packus_epi16(_mm_and_si128(d, low), zero));
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out + words), _mm_packus_epi16(_mm_srli_epi16(d, 8), zero));
    }
  }
  for (int c = 0; c < 4; ++c) previous[c] = static_cast<std::uint16_t>(_mm_extract_epi16(last[c], 7));
  return blocks;
}
#endif

// Undoes the byte shuffle and the delta code of the four planes at once,
// into interleaved RGBA words in storage order. Returns false if a word is
// not finite.
template <class Word, PixelPrecision precision>
bool unshuffle(const std::byte* raw, std::size_t count, Word* rgba) {
  // The four planes' running sums side by side: four independent chains
  // and one contiguous store per pixel (measured 2x faster than a pass per
  // plane with strided stores).
  const std::size_t words = count * 4;
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(raw);
  Word value[4] = {};
  bool bad = false;
  std::size_t i = 0;
#if defined(__SSE2__)
  if constexpr (sizeof(Word) == 2) i = unshuffleWords16<precision>(bytes, count, reinterpret_cast<std::uint16_t*>(rgba),
                                                                  reinterpret_cast<std::uint16_t*>(value), bad);
#endif
  for (; i < count; ++i)
    for (std::size_t c = 0; c < 4; ++c) {
      const std::uint8_t* plane = bytes + c * count + i;
      Word delta = 0;
      for (std::size_t b = 0; b < sizeof(Word); ++b) delta = static_cast<Word>(delta | (static_cast<Word>(plane[b * words]) << (8 * b)));
      value[c] = static_cast<Word>(value[c] + delta);
      rgba[4 * i + c] = value[c];
      bad |= nonFinite<Word, precision>(value[c]);
    }
  return !bad;
}

// Decoding reuses per-thread buffers: a finish decodes thousands of partials.
// They keep the largest partial's stored bytes and words per thread (finish
// side only), within the finish's bound of one target and one partial.
template <class T>
std::vector<T>& scratchBuffer() {
  thread_local std::vector<T> buffer;
  return buffer;
}

// Quantizes one tile row of interleaved RGBA floats into words.
template <class Word, PixelPrecision precision>
void toWords(const float* in, Word* out, std::size_t n) {
  if constexpr (precision == PixelPrecision::F16) {
    halves(in, out, n);
  } else {
    for (std::size_t i = 0; i < n; ++i) out[i] = quantize<Word, precision>(in[i]);
  }
}

template <class Word, PixelPrecision precision>
EncodedPixels encodeAs(const PartialPlane& partial, const EncodeOptions& options) {
  const int tileSize = options.tileSize;
  EncodedPixels out;
  const PixelRect& rect = partial.rect;
  out.tilesTotal = tileCount(rect, tileSize);
  out.tileMask.assign((out.tilesTotal + 7) / 8, 0);
  if (out.tilesTotal == 0) return out;
  const int width = rect.width(), tilesX = (width + tileSize - 1) / tileSize;
  static_assert(sizeof(PremultipliedRgba) == 4 * sizeof(float), "pixels are 4 packed floats");

  // Pass 1: the stored tiles' pixels as interleaved RGBA words, in storage
  // order; a tile whose words are all zero is dropped again.
  // Local buffers, not per-thread ones: this runs on solver threads, whose
  // memory kiln must not keep between steps. Left uninitialized: every word
  // read is written first (zeroing them was a pass over each buffer).
  const auto rgba = std::make_unique_for_overwrite<Word[]>(static_cast<std::size_t>(rect.area()) * 4);
  std::size_t count = 0;
  for (std::uint32_t t = 0; t < out.tilesTotal; ++t) {
    const int tx = static_cast<int>(t) % tilesX, ty = static_cast<int>(t) / tilesX;
    const int x0 = tx * tileSize, y0 = ty * tileSize;
    const int x1 = std::min(x0 + tileSize, width), y1 = std::min(y0 + tileSize, rect.height());
    const std::size_t start = count;
    Word any = 0;
    for (int y = y0; y < y1; ++y) {
      const std::size_t n = static_cast<std::size_t>(x1 - x0) * 4;
      Word* words = rgba.get() + 4 * count;
      toWords<Word, precision>(&partial.pixels[static_cast<std::size_t>(y) * width + x0].r, words, n);
      for (std::size_t i = 0; i < n; ++i) any = static_cast<Word>(any | words[i]);
      count += static_cast<std::size_t>(x1 - x0);
    }
    if (any == 0) {
      count = start;
      continue;
    }
    out.tileMask[t / 8] = static_cast<std::uint8_t>(out.tileMask[t / 8] | (1u << (t % 8)));
    ++out.tilesStored;
  }

  // Pass 2: per channel plane, delta-coded and byte-shuffled: all first
  // bytes, then all second bytes, ...
  const std::size_t words = count * 4, rawBytes = words * sizeof(Word);
  auto raw = std::make_unique_for_overwrite<std::byte[]>(rawBytes);
  Word previousOf[4] = {};
  std::size_t vectored = 0;
#if defined(__SSE2__)
  if constexpr (sizeof(Word) == 2)
    vectored = shuffleWords16(reinterpret_cast<const std::uint16_t*>(rgba.get()), count,
                              reinterpret_cast<std::uint8_t*>(raw.get()), reinterpret_cast<std::uint16_t*>(previousOf));
#endif
  for (int c = 0; c < 4; ++c) {
    std::byte* plane = raw.get() + static_cast<std::size_t>(c) * count;
    Word previous = previousOf[c];
    for (std::size_t i = vectored; i < count; ++i) {
      const Word w = rgba[4 * i + static_cast<std::size_t>(c)];
      const auto delta = static_cast<Word>(w - previous);
      previous = w;
      for (std::size_t b = 0; b < sizeof(Word); ++b)
        plane[b * words + i] = static_cast<std::byte>((delta >> (8 * b)) & 0xff);
    }
  }
  out.rawBytes = rawBytes;

  // Stored raw where compression saves nothing (noise), as the format allows.
  const std::span<const std::byte> planes(raw.get(), rawBytes);
  std::size_t bound = 0, n = 0;
  if (options.compression == PixelCompression::Lz4 && rawBytes > 0 && rawBytes <= static_cast<std::size_t>(LZ4_MAX_INPUT_SIZE))
    bound = static_cast<std::size_t>(LZ4_compressBound(static_cast<int>(rawBytes)));  // over 2 GB: stored raw
  else if (options.compression == PixelCompression::Zstd && rawBytes > 0)
    bound = ZSTD_compressBound(rawBytes);
  if (bound > 0) {
    auto packed = std::make_unique_for_overwrite<std::byte[]>(bound);
    n = options.compression == PixelCompression::Lz4
            ? compressPlanesLz4(planes, {packed.get(), bound})
            : compressPlanes(planes, options.zstdLevel, sizeof(Word), {packed.get(), bound});
    if (options.compression == PixelCompression::Zstd && ZSTD_isError(n)) n = 0;
    if (n > 0 && n < rawBytes) {
      out.storage = std::move(packed);
      out.data = {out.storage.get(), n};
      out.compression = options.compression;
      return out;
    }
  }
  out.storage = std::move(raw);
  out.data = {out.storage.get(), rawBytes};
  return out;
}

template <class Word, PixelPrecision precision>
std::string decodeAs(PartialPlane& partial, int tileSize, std::span<const std::uint8_t> mask,
                     std::uint32_t tilesStored, std::uint64_t rawBytes, PixelCompression compression,
                     std::span<const std::byte> data, const PartialTileVisitor* visit) {
  const PixelRect& rect = partial.rect;
  const std::uint32_t total = tileCount(rect, tileSize);
  if (mask.size() != (total + 7) / 8) return fmt::format("tile mask has {} bytes; expected {}", mask.size(), (total + 7) / 8);
  std::vector<bool> stored(total);
  std::uint32_t set = 0;
  for (std::uint32_t t = 0; t < total; ++t)
    if ((stored[t] = (mask[t / 8] >> (t % 8)) & 1u)) ++set;
  if (set != tilesStored) return fmt::format("tile mask marks {} tiles; the record says {}", set, tilesStored);
  std::size_t count = 0;
  forEachTileRow(rect, tileSize, stored, true, [&](int x0, int x1, int) { count += static_cast<std::size_t>(x1 - x0); });
  if (rawBytes != count * 4 * sizeof(Word))
    return fmt::format("pixel data is {} bytes; {} stored pixels need {}", rawBytes, count, count * 4 * sizeof(Word));

  std::span<const std::byte> raw = data;
  if (compression == PixelCompression::Lz4) {
    if (rawBytes > static_cast<std::uint64_t>(LZ4_MAX_INPUT_SIZE) || data.size() > static_cast<std::size_t>(INT32_MAX))
      return fmt::format("LZ4 block of {} bytes for {} raw bytes; LZ4 blocks hold at most {}", data.size(), rawBytes,
                         LZ4_MAX_INPUT_SIZE);
    // An LZ4 block expands at most ~255 times (a match length costs a byte
    // per 255): a record claiming more is refused before the buffer is sized.
    if (rawBytes / 255 > data.size() + 16)
      return fmt::format("LZ4 block of {} bytes cannot hold {} raw bytes", data.size(), rawBytes);
    std::vector<std::byte>& inflated = scratchBuffer<std::byte>();
    inflated.resize(rawBytes);
    // The safe decoder: a damaged block never writes past R bytes nor reads past D.
    const int n = LZ4_decompress_safe(reinterpret_cast<const char*>(data.data()), reinterpret_cast<char*>(inflated.data()),
                                      static_cast<int>(data.size()), static_cast<int>(rawBytes));
    // LZ4 reports a failure at input byte i as -(i + 1).
    if (n < 0)
      return fmt::format("LZ4 block of {} bytes is damaged (decoding failed at its byte {})", data.size(),
                         -static_cast<long long>(n) - 1);
    if (static_cast<std::uint64_t>(n) != rawBytes)
      return fmt::format("LZ4 block holds {} bytes; expected {}", n, rawBytes);
    raw = inflated;
  } else if (compression == PixelCompression::Zstd) {
    const unsigned long long size = ZSTD_getFrameContentSize(data.data(), data.size());
    if (size != rawBytes) return fmt::format("zstd frame holds {} bytes; expected {}", size, rawBytes);
    // As for LZ4: a frame cannot expand past its blocks' limit (an RLE
    // block, 4 bytes, stands for at most 128 KiB), so a frame claiming more
    // is refused before the buffer is sized.
    if (rawBytes > 32768 * static_cast<std::uint64_t>(data.size()) + 128 * 1024)
      return fmt::format("zstd frame of {} bytes cannot hold {} raw bytes", data.size(), rawBytes);
    std::vector<std::byte>& inflated = scratchBuffer<std::byte>();
    inflated.resize(rawBytes);
    const std::size_t n = ZSTD_decompressDCtx(decompressContext(), inflated.data(), inflated.size(), data.data(), data.size());
    if (ZSTD_isError(n) || n != rawBytes)
      return fmt::format("zstd decompression failed: {}", ZSTD_isError(n) ? ZSTD_getErrorName(n) : "short frame");
    raw = inflated;
  } else if (data.size() != rawBytes) {
    return fmt::format("pixel data is {} bytes; expected {}", data.size(), rawBytes);
  }

  static_assert(sizeof(PremultipliedRgba) == 4 * sizeof(float), "pixels are 4 packed floats");
  // Visited, each stored tile is decoded into this (in cache) and handed
  // over; dropped tiles cost nothing. Filled, every pixel of the partial is
  // written once: the dropped tiles' rows zeroed, the stored ones decoded.
  // (Zeroing the whole buffer first was half of this function's time in a
  // finish, `perf` on 512 bricks.)
  std::vector<PremultipliedRgba>& tile = scratchBuffer<PremultipliedRgba>();
  if (visit) {
    // A tile never reaches past the partial (the file's tile size may be 65535).
    tile.resize(static_cast<std::size_t>(std::min(tileSize, rect.width())) *
                static_cast<std::size_t>(std::min(tileSize, rect.height())));
  } else {
    partial.pixels.resize(static_cast<std::size_t>(rect.area()));
    forEachTileRow(rect, tileSize, stored, false, [&](int x0, int x1, int y) {
      std::fill(&partial.at(x0, y), &partial.at(x0, y) + (x1 - x0), PremultipliedRgba{});
    });
  }
#if defined(__x86_64__) || defined(__i386__)
  if constexpr (precision == PixelPrecision::F16) {
    // f16 (the default) in one pass, rows straight into the partial or the tile.
    static const bool f16c = cpuHasF16c(), hasAvx2 = cpuHasAvx2();
    const bool avx2 = hasAvx2 && !gDecodeWithoutAvx2.load(std::memory_order_relaxed);
    if (f16c) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(raw.data());
      std::uint16_t value[4] = {};
      bool bad = false;
      std::size_t done = 0;
      forEachStoredTile(rect, tileSize, stored, [&](int x0, int x1, int y0, int y1) {
        if (bad) return;  // the partial is refused: nothing more is handed over
        const auto n = static_cast<std::size_t>(x1 - x0), rows = static_cast<std::size_t>(y1 - y0);
        float* out = visit ? &tile.front().r : &partial.at(x0, y0).r;
        const std::size_t stride = visit ? n * 4 : static_cast<std::size_t>(rect.width()) * 4;
        if (avx2) unshuffleTileHalvesAvx2(bytes, count, done, n, rows, out, stride, value, bad);
        else unshuffleTileHalves(bytes, count, done, n, rows, out, stride, value, bad);
        done += n * rows;
        if (visit && !bad) (*visit)(PixelRect{x0, y0, x1, y1}, tile.data());
      });
      return bad ? "pixel data holds a non-finite value" : "";
    }
  }
#endif
  std::vector<Word>& rgba = scratchBuffer<Word>();
  rgba.resize(count * 4);
  if (!unshuffle<Word, precision>(raw.data(), count, rgba.data())) return "pixel data holds a non-finite value";
  const Word* next = rgba.data();
  if (visit) {
    forEachStoredTile(rect, tileSize, stored, [&](int x0, int x1, int y0, int y1) {
      const std::size_t n = static_cast<std::size_t>(x1 - x0) * 4;
      float* out = &tile.front().r;
      for (int y = y0; y < y1; ++y, next += n, out += n) toFloats<Word, precision>(next, out, n);
      (*visit)(PixelRect{x0, y0, x1, y1}, tile.data());
    });
    return {};
  }
  forEachTileRow(rect, tileSize, stored, true, [&](int x0, int x1, int y) {
    const std::size_t n = static_cast<std::size_t>(x1 - x0) * 4;
    toFloats<Word, precision>(next, &partial.at(x0, y).r, n);
    next += n;
  });
  return {};
}

}  // namespace

void decodeWithoutAvx2(bool without) { gDecodeWithoutAvx2.store(without); }

std::size_t bytesPerChannel(PixelPrecision precision) {
  switch (precision) {
    case PixelPrecision::U8: return 1;
    case PixelPrecision::U16:
    case PixelPrecision::F16: return 2;
    case PixelPrecision::F32: return 4;
  }
  return 0;
}

std::uint32_t tileCount(const PixelRect& rect, int tileSize) {
  if (rect.empty()) return 0;
  const auto across = static_cast<std::uint32_t>((rect.width() + tileSize - 1) / tileSize);
  const auto down = static_cast<std::uint32_t>((rect.height() + tileSize - 1) / tileSize);
  return across * down;
}

EncodedPixels encodePixels(const PartialPlane& partial, PixelPrecision precision, const EncodeOptions& options) {
  using P = PixelPrecision;
  switch (precision) {
    case P::U8: return encodeAs<std::uint8_t, P::U8>(partial, options);
    case P::U16: return encodeAs<std::uint16_t, P::U16>(partial, options);
    case P::F16: return encodeAs<std::uint16_t, P::F16>(partial, options);
    case P::F32: break;
  }
  return encodeAs<std::uint32_t, P::F32>(partial, options);
}

std::string decodePixels(PartialPlane& partial, PixelPrecision precision, int tileSize,
                         std::span<const std::uint8_t> tileMask, std::uint32_t tilesStored, std::uint64_t rawBytes,
                         PixelCompression compression, std::span<const std::byte> data,
                         const PartialTileVisitor* visit) {
  using P = PixelPrecision;
  switch (precision) {
    case P::U8:
      return decodeAs<std::uint8_t, P::U8>(partial, tileSize, tileMask, tilesStored, rawBytes, compression, data, visit);
    case P::U16:
      return decodeAs<std::uint16_t, P::U16>(partial, tileSize, tileMask, tilesStored, rawBytes, compression, data, visit);
    case P::F16:
      return decodeAs<std::uint16_t, P::F16>(partial, tileSize, tileMask, tilesStored, rawBytes, compression, data, visit);
    case P::F32: break;
  }
  return decodeAs<std::uint32_t, P::F32>(partial, tileSize, tileMask, tilesStored, rawBytes, compression, data, visit);
}

}  // namespace kiln::formats::detail
