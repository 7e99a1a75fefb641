// SPDX-License-Identifier: Apache-2.0
// 8-bit rows for PNG and PPM, four pixels at a time with SSSE3 where the CPU
// has it (every x86-64 CPU since 2011): it was a third of a PNG's encode
// time done a channel at a time (`perf` of `kiln jobs plan --measure`). The
// vector path does the scalar path's float operations in the same order, so
// both give the same bytes (tests/formats/image_io_test.cpp compares them).
#include <cstring>

#include "codecs.h"

#if defined(__x86_64__)  // not i386: its x87 scalar rounding could differ from SSE's
#include <immintrin.h>
#endif

namespace kiln::formats::detail {
namespace {

#if defined(__x86_64__)
// Returns the pixels done (a multiple of 4).
__attribute__((target("ssse3"))) std::size_t packRow8Ssse3(const PremultipliedRgba* in, std::size_t n, bool alpha,
                                                          std::uint8_t* out) {
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), top = _mm_set1_ps(255.0f), half = _mm_set1_ps(0.5f);
  // Colour lanes take the inverse of alpha, the alpha lane 1.
  const __m128 colourLanes = _mm_castsi128_ps(_mm_setr_epi32(-1, -1, -1, 0));
  const __m128i rgbOnly = _mm_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    __m128i q[4];
    for (int k = 0; k < 4; ++k) {
      __m128 p = _mm_loadu_ps(&in[i + static_cast<std::size_t>(k)].r);
      if (alpha) {
        const __m128 a = _mm_shuffle_ps(p, p, _MM_SHUFFLE(3, 3, 3, 3));
        const __m128 inverse = _mm_and_ps(_mm_div_ps(one, a), _mm_cmpgt_ps(a, zero));  // a > 0 ? 1 / a : 0
        p = _mm_mul_ps(p, _mm_or_ps(_mm_and_ps(colourLanes, inverse), _mm_andnot_ps(colourLanes, one)));
      }
      // v > 0 ? min(v, 1) : 0, NaN to 0 (maxps returns its second operand for NaN).
      const __m128 c = _mm_min_ps(_mm_max_ps(p, zero), one);
      q[k] = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(c, top), half));
    }
    const __m128i bytes = _mm_packus_epi16(_mm_packs_epi32(q[0], q[1]), _mm_packs_epi32(q[2], q[3]));
    if (alpha) {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 4 * i), bytes);
    } else {
      alignas(16) std::uint8_t rgb[16];
      _mm_store_si128(reinterpret_cast<__m128i*>(rgb), _mm_shuffle_epi8(bytes, rgbOnly));
      std::memcpy(out + 3 * i, rgb, 12);
    }
  }
  return i;
}
#endif

// Either width, one pixel at a time.
template <class Word>
void packRowScalar(const PremultipliedRgba* in, std::size_t n, bool alpha, Word* out) {
  constexpr float top = sizeof(Word) == 2 ? 65535.0f : 255.0f;
  for (std::size_t x = 0; x < n; ++x) {
    PremultipliedRgba p = in[x];
    if (alpha) {
      const float inverse = p.a > 0 ? 1.0f / p.a : 0.0f;
      p = {p.r * inverse, p.g * inverse, p.b * inverse, p.a};
    }
    *out++ = static_cast<Word>(quantize(p.r, top));
    *out++ = static_cast<Word>(quantize(p.g, top));
    *out++ = static_cast<Word>(quantize(p.b, top));
    if (alpha) *out++ = static_cast<Word>(quantize(p.a, top));
  }
}

}  // namespace

void packRow8Scalar(const PremultipliedRgba* in, std::size_t n, bool alpha, std::uint8_t* out) {
  packRowScalar(in, n, alpha, out);
}

void packRow16(const PremultipliedRgba* in, std::size_t n, bool alpha, std::uint16_t* out) {
  packRowScalar(in, n, alpha, out);
}

void packRow8(const PremultipliedRgba* in, std::size_t n, bool alpha, std::uint8_t* out) {
  std::size_t done = 0;
#if defined(__x86_64__)
  static const bool ssse3 = __builtin_cpu_supports("ssse3");
  if (ssse3) done = packRow8Ssse3(in, n, alpha, out);
#endif
  packRow8Scalar(in + done, n - done, alpha, out + done * (alpha ? 4 : 3));
}

}  // namespace kiln::formats::detail
