#include "features/orb_extractor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#endif

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/orb_pattern.h"
#include "util/check.h"

namespace slamdb {
namespace {

// cv::FAST tests a circle of radius 3 and reports no corner within 3 pixels
// of the image it is given.
constexpr int kFastRadius = 3;

// Side of the Gaussian kernel (and its sigma) smoothing a level before the
// binary tests, as ORB and ORB-SLAM do.
constexpr int kBlurKernel = 7;
constexpr double kBlurSigma = 2.0;

// The rBRIEF sample points (two per test, in test order) as floats, x and y
// apart, so that rotating them is a vector loop.
constexpr int kPatternSamples = 2 * internal::kOrbPatternTests;
struct PatternPoints {
  alignas(16) float x[kPatternSamples];
  alignas(16) float y[kPatternSamples];
};

const PatternPoints& Pattern() {
  // Built once; static initialisation is thread-safe.
  static const PatternPoints points = [] {
    PatternPoints p;
    const int8_t* xy = &internal::kOrbPattern31[0][0];
    for (int i = 0; i < kPatternSamples; ++i) {
      p.x[i] = xy[2 * i];
      p.y[i] = xy[2 * i + 1];
    }
    return p;
  }();
  return points;
}

// The Gaussian kernel of the smoothing, in float as GaussianBlur makes it.
cv::Mat BlurKernel() {
  return cv::getGaussianKernel(kBlurKernel, kBlurSigma, CV_32F);
}

// Smooths `level` for the binary tests into `smoothed` (same size; may be a
// view into a larger buffer). OpenCV's ORB blurs a view into its reflect-
// padded pyramid; GaussianBlur on a view skips its fixed-point 8-bit path and
// runs sepFilter2D with the float kernel, which gives different bits from
// GaussianBlur on a bare image. Calling that sepFilter2D directly on the
// level, with reflect-101 borders, gives cv::ORB's bits (checked on every
// level of vamr_desk and by DescriptorsEqualOpenCvOrbAtLevelZero) without
// the padded copy. BORDER_ISOLATED: `level` may itself be a view into a
// larger buffer whose other pixels must not act as its border.
void SmoothLevel(const cv::Mat& level, const cv::Mat& kernel,
                 cv::Mat* smoothed) {
  cv::sepFilter2D(level, *smoothed, CV_8U, kernel, kernel, cv::Point(-1, -1),
                  0, cv::BORDER_REFLECT_101 | cv::BORDER_ISOLATED);
}

// True when corner a should be kept over corner b: the stronger one, ties
// broken by position so that the choice never depends on container order.
bool Stronger(const FastCorner& a, const FastCorner& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// ORB-SLAM's cell layout over a detection region: about cell_size square
// cells, round(width / cell_size) columns of ceil(width / columns) pixels
// (rows alike), the last ones clipped to the region (and empty when the
// rounding leaves nothing for them).
struct CellGrid {
  CellGrid(const cv::Rect& region, int cell_size) : region(region) {
    num_cols = std::max(1, static_cast<int>(std::lround(
                               static_cast<double>(region.width) / cell_size)));
    num_rows = std::max(1, static_cast<int>(std::lround(
                               static_cast<double>(region.height) / cell_size)));
    cell_w = (region.width + num_cols - 1) / num_cols;
    cell_h = (region.height + num_rows - 1) / num_rows;
  }
  int NumCells() const { return num_cols * num_rows; }
  // The cell of a pixel inside the region (never an empty one).
  int IndexOf(int x, int y) const {
    return (y - region.y) / cell_h * num_cols + (x - region.x) / cell_w;
  }
  // Cell `index`, clipped to the region; may be empty.
  cv::Rect Cell(int index) const {
    const int x0 = region.x + index % num_cols * cell_w;
    const int y0 = region.y + index / num_cols * cell_h;
    const int x1 = std::min(x0 + cell_w, region.x + region.width);
    const int y1 = std::min(y0 + cell_h, region.y + region.height);
    return cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
  }

  cv::Rect region;
  int num_cols = 1, num_rows = 1, cell_w = 1, cell_h = 1;
};

// The FAST circle in cv::FAST's order (its makeOffsets for the 16-pixel
// pattern): (dx, dy) around the centre, contiguous along the circle.
constexpr int kCircle[16][2] = {
    {0, 3},  {1, 3},   {2, 2},   {3, 1},   {3, 0},  {3, -1}, {2, -2}, {1, -3},
    {0, -3}, {-1, -3}, {-2, -2}, {-3, -1}, {-3, 0}, {-3, 1}, {-2, 2}, {-1, 3}};

// Pixel offsets of the circle in an image with row step `step`.
void CircleOffsets(int step, int offsets[16]) {
  for (int k = 0; k < 16; ++k)
    offsets[k] = kCircle[k][0] + kCircle[k][1] * step;
}

// What cv::FAST (9 of 16) decides from, for one pixel: the arc strength A,
// the largest over the 16 arcs of 9 contiguous circle pixels and over both
// polarities of the smallest difference to the centre along the arc
// (differences of the wrong sign count as 0). The pixel is a corner at
// threshold t exactly when A > t, and cv::FAST's score (cornerScore<16>) is
// then A - 1: it returns the largest t at which the pixel is still a corner.
int ArcStrength(const uint8_t* p, const int* circle) {
  const int v = p[0];
  int dark[16], bright[16];
  for (int k = 0; k < 16; ++k) {
    const int x = p[circle[k]];
    dark[k] = std::max(v - x, 0);
    bright[k] = std::max(x - v, 0);
  }
  int best = 0;
  for (int k = 0; k < 16; ++k) {
    int d = 255, b = 255;
    for (int j = 0; j < 9; ++j) {
      d = std::min(d, dark[(k + j) & 15]);
      b = std::min(b, bright[(k + j) & 15]);
    }
    best = std::max(best, std::max(d, b));
  }
  return best;
}

#if CV_SIMD128
// The largest over the 16 cyclic windows of 9 of e[k], per lane: windows of
// 2, 4, 8, then 9 by repeated minima.
cv::v_uint8x16 MaxOfMin9(const cv::v_uint8x16 e[16]) {
  cv::v_uint8x16 m2[16], m4[16];
  for (int k = 0; k < 16; ++k) m2[k] = cv::v_min(e[k], e[(k + 1) & 15]);
  for (int k = 0; k < 16; ++k) m4[k] = cv::v_min(m2[k], m2[(k + 2) & 15]);
  cv::v_uint8x16 best = cv::v_setzero_u8();
  for (int k = 0; k < 16; ++k) {
    const cv::v_uint8x16 m8 = cv::v_min(m4[k], m4[(k + 4) & 15]);
    best = cv::v_max(best, cv::v_min(m8, e[(k + 8) & 15]));
  }
  return best;
}

// Lanes where x > t (unsigned): x - t saturates to 0 exactly elsewhere.
bool AnyAbove(const cv::v_uint8x16& x, const cv::v_uint8x16& t) {
  return !cv::v_check_all((x - t) == cv::v_setzero_u8());
}

// The arc strength (see ArcStrength) of one polarity where it can exceed
// `threshold`, else at most `threshold` (then its value does not matter).
// e[k] = the saturated differences at the circle pixels; only the even k
// are read before the cheap bound, the odd ones are filled by `fill_odd`
// when needed. Every arc of 9 holds 4 consecutive even positions, so their
// minimum bounds the arc's.
template <typename FillOdd>
cv::v_uint8x16 PolarityStrength(cv::v_uint8x16 e[16],
                                const cv::v_uint8x16& threshold,
                                FillOdd fill_odd) {
  cv::v_uint8x16 m2[8];
  for (int j = 0; j < 8; ++j) m2[j] = cv::v_min(e[2 * j], e[(2 * j + 2) & 15]);
  cv::v_uint8x16 bound = cv::v_setzero_u8();
  for (int j = 0; j < 8; ++j) {
    bound = cv::v_max(bound, cv::v_min(m2[j], m2[(j + 2) & 7]));
  }
  if (!AnyAbove(bound, threshold)) return cv::v_setzero_u8();
  fill_odd(e);
  return MaxOfMin9(e);
}

// The largest over the 4 pairs of neighbouring compass points (k = 0, 4,
// 8, 12) of the smaller of the two: a bound of the arc strength, since
// every arc of 9 holds such a pair (cv::FAST's early exit).
cv::v_uint8x16 CompassBound(const cv::v_uint8x16& e0, const cv::v_uint8x16& e4,
                            const cv::v_uint8x16& e8,
                            const cv::v_uint8x16& e12) {
  return cv::v_max(cv::v_max(cv::v_min(e0, e4), cv::v_min(e4, e8)),
                   cv::v_max(cv::v_min(e8, e12), cv::v_min(e12, e0)));
}

// FAST scores of the 16 pixels from p on: A - 1 where A > threshold (see
// ArcStrength), else 0. Differences are u8 with saturation (u8 - saturates
// at 0), which is the clamping ArcStrength does.
cv::v_uint8x16 FastScores16(const uint8_t* p, const int* circle,
                            const cv::v_uint8x16& threshold) {
  const cv::v_uint8x16 v = cv::v_load(p);
  cv::v_uint8x16 x[16];
  for (int k = 0; k < 16; k += 4) x[k] = cv::v_load(p + circle[k]);
  const bool bright_possible = AnyAbove(
      CompassBound(x[0] - v, x[4] - v, x[8] - v, x[12] - v), threshold);
  const bool dark_possible = AnyAbove(
      CompassBound(v - x[0], v - x[4], v - x[8], v - x[12]), threshold);
  if (!bright_possible && !dark_possible) return cv::v_setzero_u8();
  for (int k = 2; k < 16; k += 4) x[k] = cv::v_load(p + circle[k]);
  bool odd_loaded = false;
  auto load_odd = [&]() {
    if (odd_loaded) return;
    for (int k = 1; k < 16; k += 2) x[k] = cv::v_load(p + circle[k]);
    odd_loaded = true;
  };
  cv::v_uint8x16 strength = cv::v_setzero_u8();
  cv::v_uint8x16 e[16];
  if (bright_possible) {
    for (int k = 0; k < 16; k += 2) e[k] = x[k] - v;
    strength = PolarityStrength(e, threshold, [&](cv::v_uint8x16* d) {
      load_odd();
      for (int k = 1; k < 16; k += 2) d[k] = x[k] - v;
    });
  }
  if (dark_possible) {
    for (int k = 0; k < 16; k += 2) e[k] = v - x[k];
    strength = cv::v_max(strength,
                         PolarityStrength(e, threshold, [&](cv::v_uint8x16* d) {
                           load_odd();
                           for (int k = 1; k < 16; k += 2) d[k] = v - x[k];
                         }));
  }
  // A - 1 where A > threshold: A - threshold saturates to 0 elsewhere.
  const cv::v_uint8x16 above = (strength - threshold) != cv::v_setzero_u8();
  return (strength - cv::v_setall_u8(1)) & above;
}
#endif

#if defined(__GNUC__) && defined(__x86_64__)
// FastScores16 on 32 pixels at a time with AVX2, for CPUs that have it (the
// build targets plain x86-64, so OpenCV's universal intrinsics stop at 128
// bits here; cv::FAST itself dispatches to AVX2 at run time). The same
// integer operations lane by lane, so the same scores; compiled for AVX2
// by the target attribute and called only after a CPU check. (GCC does not
// inline functions of a lower target into these, hence no lambdas.)
#define SLAMDB_FAST_AVX2 1

__attribute__((target("avx2"))) inline bool AnyAboveAvx2(__m256i x, __m256i t) {
  const __m256i excess = _mm256_subs_epu8(x, t);
  return !_mm256_testz_si256(excess, excess);
}

__attribute__((target("avx2"))) inline __m256i MaxOfMin9Avx2(
    const __m256i e[16]) {
  __m256i m2[16], m4[16];
  for (int k = 0; k < 16; ++k) m2[k] = _mm256_min_epu8(e[k], e[(k + 1) & 15]);
  for (int k = 0; k < 16; ++k) {
    m4[k] = _mm256_min_epu8(m2[k], m2[(k + 2) & 15]);
  }
  __m256i best = _mm256_setzero_si256();
  for (int k = 0; k < 16; ++k) {
    const __m256i m8 = _mm256_min_epu8(m4[k], m4[(k + 4) & 15]);
    best = _mm256_max_epu8(best, _mm256_min_epu8(m8, e[(k + 8) & 15]));
  }
  return best;
}

__attribute__((target("avx2"))) inline __m256i EvenBoundAvx2(
    const __m256i e[16]) {
  __m256i m2[8];
  for (int j = 0; j < 8; ++j) {
    m2[j] = _mm256_min_epu8(e[2 * j], e[(2 * j + 2) & 15]);
  }
  __m256i bound = _mm256_setzero_si256();
  for (int j = 0; j < 8; ++j) {
    bound = _mm256_max_epu8(bound, _mm256_min_epu8(m2[j], m2[(j + 2) & 7]));
  }
  return bound;
}

__attribute__((target("avx2"))) inline __m256i CompassBoundAvx2(__m256i e0,
                                                                __m256i e4,
                                                                __m256i e8,
                                                                __m256i e12) {
  return _mm256_max_epu8(
      _mm256_max_epu8(_mm256_min_epu8(e0, e4), _mm256_min_epu8(e4, e8)),
      _mm256_max_epu8(_mm256_min_epu8(e8, e12), _mm256_min_epu8(e12, e0)));
}

__attribute__((target("avx2"))) inline __m256i LoadAvx2(const uint8_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// As FastScores16, for the 32 pixels from p on.
__attribute__((target("avx2"))) inline __m256i FastScores32(const uint8_t* p,
                                                            const int* circle,
                                                            __m256i threshold) {
  const __m256i v = LoadAvx2(p);
  __m256i x[16];
  for (int k = 0; k < 16; k += 4) x[k] = LoadAvx2(p + circle[k]);
  const bool bright_possible = AnyAboveAvx2(
      CompassBoundAvx2(_mm256_subs_epu8(x[0], v), _mm256_subs_epu8(x[4], v),
                       _mm256_subs_epu8(x[8], v), _mm256_subs_epu8(x[12], v)),
      threshold);
  const bool dark_possible = AnyAboveAvx2(
      CompassBoundAvx2(_mm256_subs_epu8(v, x[0]), _mm256_subs_epu8(v, x[4]),
                       _mm256_subs_epu8(v, x[8]), _mm256_subs_epu8(v, x[12])),
      threshold);
  if (!bright_possible && !dark_possible) return _mm256_setzero_si256();
  for (int k = 2; k < 16; k += 4) x[k] = LoadAvx2(p + circle[k]);
  bool odd_loaded = false;
  __m256i strength = _mm256_setzero_si256();
  __m256i e[16];
  if (bright_possible) {
    for (int k = 0; k < 16; k += 2) e[k] = _mm256_subs_epu8(x[k], v);
    if (AnyAboveAvx2(EvenBoundAvx2(e), threshold)) {
      for (int k = 1; k < 16; k += 2) x[k] = LoadAvx2(p + circle[k]);
      odd_loaded = true;
      for (int k = 1; k < 16; k += 2) e[k] = _mm256_subs_epu8(x[k], v);
      strength = MaxOfMin9Avx2(e);
    }
  }
  if (dark_possible) {
    for (int k = 0; k < 16; k += 2) e[k] = _mm256_subs_epu8(v, x[k]);
    if (AnyAboveAvx2(EvenBoundAvx2(e), threshold)) {
      if (!odd_loaded) {
        for (int k = 1; k < 16; k += 2) x[k] = LoadAvx2(p + circle[k]);
      }
      for (int k = 1; k < 16; k += 2) e[k] = _mm256_subs_epu8(v, x[k]);
      strength = _mm256_max_epu8(strength, MaxOfMin9Avx2(e));
    }
  }
  // A - 1 where A > threshold, else 0.
  const __m256i not_above = _mm256_cmpeq_epi8(
      _mm256_subs_epu8(strength, threshold), _mm256_setzero_si256());
  return _mm256_andnot_si256(not_above,
                             _mm256_subs_epu8(strength, _mm256_set1_epi8(1)));
}

// Scores of a row of w >= 32 pixels from `row` on into out[0, w).
__attribute__((target("avx2"))) void FastScoresRowAvx2(const uint8_t* row,
                                                       int w, const int* circle,
                                                       int threshold,
                                                       uint8_t* out) {
  const __m256i t = _mm256_set1_epi8(static_cast<char>(threshold));
  int c = 0;
  for (; c + 32 <= w; c += 32) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + c),
                        FastScores32(row + c, circle, t));
  }
  if (c < w) {
    c = w - 32;
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + c),
                        FastScores32(row + c, circle, t));
  }
}

// Scores of the 32 pixels from `row` on into block[0, 32).
__attribute__((target("avx2"))) void FastScoresBlockAvx2(const uint8_t* row,
                                                         const int* circle,
                                                         int threshold,
                                                         uint8_t* block) {
  const __m256i t = _mm256_set1_epi8(static_cast<char>(threshold));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(block),
                      FastScores32(row, circle, t));
}

__attribute__((target("avx2"))) inline __m128i Load16(const uint8_t* p) {
  return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
}

// The sum of the 8 int32 lanes.
__attribute__((target("avx2"))) inline int SumAvx2(__m256i x) {
  const __m128i half =
      _mm_add_epi32(_mm256_castsi256_si128(x), _mm256_extracti128_si256(x, 1));
  const __m128i quarter = _mm_add_epi32(half, _mm_srli_si128(half, 8));
  return _mm_cvtsi128_si32(_mm_add_epi32(quarter, _mm_srli_si128(quarter, 4)));
}

// CentroidMomentsRadius15 with 16 pixels per instruction: a patch row is
// the same two 16-byte loads, each widened to one vector of 16 int16.
__attribute__((target("avx2"))) void CentroidMomentsRadius15Avx2(
    const uint8_t* center, int step, const int* umax, int* m10, int* m01) {
  const __m256i u_lanes[2] = {
      _mm256_setr_epi16(-15, -14, -13, -12, -11, -10, -9, -8, -7, -6, -5, -4,
                        -3, -2, -1, 0),
      _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15)};
  // |u|, and 16 for the duplicate u = 0 (never inside a row).
  const __m256i abs_u_lanes[2] = {
      _mm256_setr_epi16(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0),
      _mm256_setr_epi16(16, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15)};
  __m256i below[2], above[2];
  below[0] = _mm256_cvtepu8_epi16(Load16(center - 15));
  below[1] = _mm256_cvtepu8_epi16(Load16(center));
  __m256i acc10 = _mm256_setzero_si256();
  __m256i acc01 = _mm256_setzero_si256();
  for (int k = 0; k < 2; ++k) {
    const __m256i inside =
        _mm256_cmpgt_epi16(_mm256_set1_epi16(16), abs_u_lanes[k]);
    acc10 = _mm256_add_epi32(
        acc10,
        _mm256_madd_epi16(below[k], _mm256_and_si256(u_lanes[k], inside)));
  }
  for (int v = 1; v <= 15; ++v) {
    below[0] = _mm256_cvtepu8_epi16(Load16(center + v * step - 15));
    below[1] = _mm256_cvtepu8_epi16(Load16(center + v * step));
    above[0] = _mm256_cvtepu8_epi16(Load16(center - v * step - 15));
    above[1] = _mm256_cvtepu8_epi16(Load16(center - v * step));
    const __m256i limit = _mm256_set1_epi16(static_cast<int16_t>(umax[v] + 1));
    const __m256i weight_v = _mm256_set1_epi16(static_cast<int16_t>(v));
    for (int k = 0; k < 2; ++k) {
      const __m256i inside = _mm256_cmpgt_epi16(limit, abs_u_lanes[k]);
      acc10 = _mm256_add_epi32(
          acc10, _mm256_madd_epi16(_mm256_add_epi16(below[k], above[k]),
                                   _mm256_and_si256(u_lanes[k], inside)));
      acc01 = _mm256_add_epi32(
          acc01, _mm256_madd_epi16(_mm256_sub_epi16(below[k], above[k]),
                                   _mm256_and_si256(weight_v, inside)));
    }
  }
  *m10 = SumAvx2(acc10);
  *m01 = SumAvx2(acc01);
}

// ComputeOrbDescriptor's offsets of the rotated pattern points, 8 per
// instruction: the same float products and differences (no fused
// multiply-add: the target is AVX2 alone), the same rounding to nearest
// even, the offset by AVX2's 32-bit multiply.
__attribute__((target("avx2"))) void RotatedOffsetsAvx2(const float* px,
                                                        const float* py,
                                                        float a, float b,
                                                        int step, int* offset) {
  const __m256 va = _mm256_set1_ps(a);
  const __m256 vb = _mm256_set1_ps(b);
  const __m256i vstep = _mm256_set1_epi32(step);
  for (int i = 0; i < kPatternSamples; i += 8) {
    const __m256 x = _mm256_loadu_ps(px + i);
    const __m256 y = _mm256_loadu_ps(py + i);
    const __m256i dx = _mm256_cvtps_epi32(
        _mm256_sub_ps(_mm256_mul_ps(x, va), _mm256_mul_ps(y, vb)));
    const __m256i dy = _mm256_cvtps_epi32(
        _mm256_add_ps(_mm256_mul_ps(x, vb), _mm256_mul_ps(y, va)));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(offset + i),
                        _mm256_add_epi32(_mm256_mullo_epi32(dy, vstep), dx));
  }
}
#endif

// Whether FastOnRect may run its AVX2 code (OpenCV's CPU check, which also
// honours OPENCV_CPU_DISABLE).
bool CpuHasAvx2() {
#ifdef SLAMDB_FAST_AVX2
  return cv::checkHardwareSupport(CV_CPU_AVX2);
#else
  return false;
#endif
}

// A byte buffer that grows without initializing its bytes (std::vector
// zero-fills what it adds).
struct ByteBuffer {
  uint8_t* Reserve(size_t size) {
    if (size > capacity) {
      data.reset(new uint8_t[size]);
      capacity = size;
    }
    return data.get();
  }
  std::unique_ptr<uint8_t[]> data;
  size_t capacity = 0;
};

// cv::FAST with non-maximum suppression on `rect` grown by kFastRadius (so
// that corners fall on every pixel of `rect`, none outside it), bit for bit,
// appended to *corners in its order (row-major). `scores` is working memory;
// use_avx2: the CPU has AVX2 (same output either way). The rect grown by
// kFastRadius must lie inside `level`.
void FastOnRect(const cv::Mat& level, const cv::Rect& rect, int threshold,
                bool use_avx2, ByteBuffer* scores,
                std::vector<FastCorner>* corners) {
  if (rect.width <= 0 || rect.height <= 0) return;
  int circle[16];
  CircleOffsets(static_cast<int>(level.step), circle);
  // Scores of the rect's pixels with a zero border: cv::FAST scores no pixel
  // outside its image's interior, so those count as 0 in the suppression.
  const int w = rect.width, h = rect.height;
  const int sstep = w + 2;
  // Every pixel of the rect gets a score below; only the border is zeroed.
  uint8_t* buffer = scores->Reserve(static_cast<size_t>(sstep) * (h + 2));
  std::fill_n(buffer, sstep, 0);
  std::fill_n(buffer + static_cast<size_t>(sstep) * (h + 1), sstep, 0);
  uint8_t* score0 = buffer + sstep + 1;
#if CV_SIMD128
  const cv::v_uint8x16 vthreshold =
      cv::v_setall_u8(static_cast<uint8_t>(threshold));
#endif
  for (int r = 0; r < h; ++r) {
    const uint8_t* row = level.ptr<uint8_t>(rect.y + r) + rect.x;
    uint8_t* out = score0 + r * sstep;
    out[-1] = out[w] = 0;
    int c = 0;
#ifdef SLAMDB_FAST_AVX2
    if (use_avx2 && w >= 32) {
      FastScoresRowAvx2(row, w, circle, threshold, out);
      continue;
    }
    // A narrower row (the retried cells are about 30 pixels wide) as one
    // block of 32 where the level reaches that far (its pixels are read, the
    // extra lanes' scores dropped), rather than two blocks of 16.
    if (use_avx2 && rect.x + 32 + kFastRadius <= level.cols) {
      uint8_t block[32];
      FastScoresBlockAvx2(row, circle, threshold, block);
      std::memcpy(out, block, w);
      continue;
    }
#endif
#if CV_SIMD128
    if (w >= 16) {
      for (; c + 16 <= w; c += 16) {
        cv::v_store(out + c, FastScores16(row + c, circle, vthreshold));
      }
      // The last, partial block again as a full one ending at the rect's
      // border: its pixels' scores do not depend on the block.
      if (c < w) {
        c = w - 16;
        cv::v_store(out + c, FastScores16(row + c, circle, vthreshold));
        c = w;
      }
    }
#endif
    for (; c < w; ++c) {
      const int a = ArcStrength(row + c, circle);
      out[c] = a > threshold ? static_cast<uint8_t>(a - 1) : 0;
    }
  }
  // Non-maximum suppression as cv::FAST's: kept when strictly above all 8
  // neighbours (a zero score is no corner and never kept).
  auto emit = [&](int r, int col, int s) {
    FastCorner corner;
    corner.x = rect.x + col;
    corner.y = rect.y + r;
    corner.response = static_cast<float>(s);
    corners->push_back(corner);
  };
  for (int r = 0; r < h; ++r) {
    const uint8_t* mid = score0 + r * sstep;
    const uint8_t* up = mid - sstep;
    const uint8_t* down = mid + sstep;
    int c = 0;
#if CV_SIMD128
    // Blocks of 16; a partial last block runs as the full one ending at the
    // rect's border, its lanes already done masked off.
    for (int done = 0; done < w && w >= 16; done = c + 16) {
      c = std::min(done, w - 16);
      const cv::v_uint8x16 s = cv::v_load(mid + c);
      if (cv::v_check_all(s == cv::v_setzero_u8())) continue;
      const cv::v_uint8x16 neighbours = cv::v_max(
          cv::v_max(cv::v_max(cv::v_load(mid + c - 1), cv::v_load(mid + c + 1)),
                    cv::v_max(cv::v_load(up + c - 1), cv::v_load(up + c))),
          cv::v_max(cv::v_max(cv::v_load(up + c + 1), cv::v_load(down + c - 1)),
                    cv::v_max(cv::v_load(down + c), cv::v_load(down + c + 1))));
      // s > neighbours, unsigned: s - neighbours does not saturate to 0.
      const cv::v_uint8x16 keep = (s - neighbours) != cv::v_setzero_u8();
      const int first_new = done - c;
      unsigned bits =
          static_cast<unsigned>(cv::v_signmask(keep)) >> first_new << first_new;
      for (; bits != 0; bits &= bits - 1) {
        const int lane = __builtin_ctz(bits);
        emit(r, c + lane, mid[c + lane]);
      }
    }
    if (w >= 16) continue;
#endif
    for (; c < w; ++c) {
      const int s = mid[c];
      if (s > mid[c - 1] && s > mid[c + 1] && s > up[c - 1] && s > up[c] &&
          s > up[c + 1] && s > down[c - 1] && s > down[c] && s > down[c + 1]) {
        emit(r, c, s);
      }
    }
  }
}

// Working memory of the corner detection, reused from level to level so
// that it allocates a few times per Extract instead of for every FAST call.
struct DetectScratch {
  ByteBuffer scores;
  std::vector<uint8_t> cell_filled;
  bool use_avx2 = CpuHasAvx2();
};

void DetectFastCorners(const cv::Mat& level, const cv::Rect& region,
                       const OrbOptions& options, DetectScratch* scratch,
                       std::vector<FastCorner>* corners) {
  corners->clear();
  if (region.width <= 0 || region.height <= 0) return;
  THROW_CHECK(
      (cv::Rect(kFastRadius, kFastRadius, level.cols - 2 * kFastRadius,
                level.rows - 2 * kFastRadius) &
       region) == region);
  // One FAST over the whole region rather than one per cell: per-cell calls
  // (about 400 at level 0) each pay call and allocation overhead, rescan a
  // kFastRadius margin (+44% pixels for 30-pixel cells) and run mostly
  // scalar code on rows only 36 pixels wide. Away from cell borders the
  // corners are the same; on a cell's border row or column a corner can now
  // be suppressed by a stronger neighbour in the next cell, which per-cell
  // FAST never compares it with.
  FastOnRect(level, region, options.fast_threshold, scratch->use_avx2,
             &scratch->scores, corners);

  // As ORB-SLAM, a cell without a corner tries again, alone, with the low
  // threshold, so that weakly textured parts of the image still get some.
  // (A third of the cells on vamr_desk: cv::FAST's per-call cost and its
  // scalar code on 36-pixel rows made these retries half the detection
  // time; FastOnRect has neither.)
  const CellGrid grid(region, options.cell_size);
  scratch->cell_filled.assign(grid.NumCells(), 0);
  for (const FastCorner& c : *corners) {
    scratch->cell_filled[grid.IndexOf(c.x, c.y)] = 1;
  }
  for (int i = 0; i < grid.NumCells(); ++i) {
    if (scratch->cell_filled[i]) continue;
    const cv::Rect cell = grid.Cell(i);
    if (cell.empty()) continue;
    FastOnRect(level, cell, options.min_fast_threshold, scratch->use_avx2,
               &scratch->scores, corners);
  }
}

// An axis-aligned node of the distribution quadtree; its corners are the
// indices members[begin, end) of the tree's member list.
struct QuadNode {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int begin = 0, end = 0;

  int Size() const { return end - begin; }
  bool CanSplit() const {
    return Size() > 1 && (x1 - x0 > 1.0 || y1 - y0 > 1.0);
  }
};

// Working memory of DistributeQuadtree, reused from level to level: the
// tree used to allocate a vector per node (thousands per frame).
struct QuadtreeScratch {
  std::vector<int> members;  // Corner indices, grouped by node.
  std::vector<int> moved;    // Temporary copy of a node's members.
  std::vector<QuadNode> nodes, next, children;
  std::vector<int> order;
  std::vector<uint8_t> was_split;
};

// Splits a node into its (up to four) non-empty quadrants, appended to
// *children in quadrant order. The children's members are the node's,
// regrouped in place; their order within a node does not matter (the
// strongest corner is chosen by a total order).
void SplitNode(const QuadNode& node, const std::vector<FastCorner>& corners,
               QuadtreeScratch* scratch) {
  const double xm = 0.5 * (node.x0 + node.x1);
  const double ym = 0.5 * (node.y0 + node.y1);
  int* members = scratch->members.data();
  scratch->moved.assign(members + node.begin, members + node.end);
  int count[4] = {0, 0, 0, 0};
  auto quadrant = [&corners, xm, ym](int i) {
    return (corners[i].x >= xm ? 1 : 0) + (corners[i].y >= ym ? 2 : 0);
  };
  for (int i : scratch->moved) ++count[quadrant(i)];
  int start[4];
  start[0] = node.begin;
  for (int q = 1; q < 4; ++q) start[q] = start[q - 1] + count[q - 1];
  for (int q = 0; q < 4; ++q) {
    if (count[q] == 0) continue;
    QuadNode child;
    child.x0 = (q & 1) ? xm : node.x0;
    child.x1 = (q & 1) ? node.x1 : xm;
    child.y0 = (q & 2) ? ym : node.y0;
    child.y1 = (q & 2) ? node.y1 : ym;
    child.begin = start[q];
    child.end = start[q] + count[q];
    scratch->children.push_back(child);
  }
  for (int i : scratch->moved) members[start[quadrant(i)]++] = i;
}

// Spreads corners over the region [x0, x1) x [y0, y1): splits quadtree nodes
// (most populated first) until there are at least `target` nodes or none can
// be split, keeps the strongest corner of each node and, if that leaves more
// than `target`, the `target` strongest of those. As ORB-SLAM's
// DistributeOctTree, the initial nodes are about square vertical strips.
// Replaces *kept, in row-major order.
void DistributeQuadtree(const std::vector<FastCorner>& corners, int x0, int y0,
                        int x1, int y1, int target, QuadtreeScratch* scratch,
                        std::vector<FastCorner>* kept) {
  kept->clear();
  if (corners.empty() || target <= 0) return;
  const int num_corners = static_cast<int>(corners.size());
  const double width = x1 - x0;
  const double height = y1 - y0;
  const int num_strips =
      std::max(1, static_cast<int>(std::lround(width / height)));
  const double strip_w = width / num_strips;
  auto strip_of = [&](const FastCorner& c) {
    const int s = static_cast<int>((c.x - x0) / strip_w);
    return std::min(std::max(s, 0), num_strips - 1);
  };
  // Members grouped by strip (a counting sort), strips left to right.
  std::vector<QuadNode>& nodes = scratch->nodes;
  nodes.assign(num_strips, QuadNode());
  for (const FastCorner& c : corners) ++nodes[strip_of(c)].end;
  int start = 0;
  for (int s = 0; s < num_strips; ++s) {
    nodes[s].x0 = x0 + s * strip_w;
    nodes[s].x1 = s + 1 == num_strips ? x1 : x0 + (s + 1) * strip_w;
    nodes[s].y0 = y0;
    nodes[s].y1 = y1;
    const int size = nodes[s].end;
    nodes[s].begin = nodes[s].end = start;
    start += size;
  }
  scratch->members.resize(num_corners);
  for (int i = 0; i < num_corners; ++i) {
    scratch->members[nodes[strip_of(corners[i])].end++] = i;
  }
  nodes.erase(std::remove_if(nodes.begin(), nodes.end(),
                             [](const QuadNode& n) { return n.Size() == 0; }),
              nodes.end());

  while (static_cast<int>(nodes.size()) < target) {
    std::vector<int>& order = scratch->order;
    order.clear();
    for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
      if (nodes[i].CanSplit()) order.push_back(i);
    }
    if (order.empty()) break;
    std::stable_sort(order.begin(), order.end(), [&nodes](int a, int b) {
      return nodes[a].Size() > nodes[b].Size();
    });
    scratch->was_split.assign(nodes.size(), 0);
    scratch->children.clear();
    int count = static_cast<int>(nodes.size());
    for (int i : order) {
      if (count >= target) break;
      const size_t before = scratch->children.size();
      SplitNode(nodes[i], corners, scratch);
      count += static_cast<int>(scratch->children.size() - before) - 1;
      scratch->was_split[i] = 1;
    }
    // Unsplit nodes keep their order, the children follow in split order.
    std::vector<QuadNode>& next = scratch->next;
    next.clear();
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (!scratch->was_split[i]) next.push_back(nodes[i]);
    }
    next.insert(next.end(), scratch->children.begin(),
                scratch->children.end());
    nodes.swap(next);
  }

  kept->reserve(nodes.size());
  for (const QuadNode& node : nodes) {
    int best = scratch->members[node.begin];
    for (int m = node.begin; m < node.end; ++m) {
      const int i = scratch->members[m];
      if (Stronger(corners[i], corners[best])) best = i;
    }
    kept->push_back(corners[best]);
  }
  if (static_cast<int>(kept->size()) > target) {
    std::stable_sort(kept->begin(), kept->end(), Stronger);
    kept->resize(target);
  }
  // Row-major order: independent of how the tree was split.
  std::sort(kept->begin(), kept->end(),
            [](const FastCorner& a, const FastCorner& b) {
              return a.y != b.y ? a.y < b.y : a.x < b.x;
            });
}

#if CV_SIMD128
// The moments of IntensityCentroidAngle for the radius-15 patch, eight
// pixels per instruction (the scalar loops do not vectorize well: rows
// have varying widths). A patch row, u in [-15, 15], is two 16-byte loads,
// [-15, 0] and [0, 15] (u = 0 counted once), so that no pixel beyond the
// radius is read; pixels beyond the row's half width get weight 0.
void CentroidMomentsRadius15(const uint8_t* center, int step,
                             const std::vector<int>& umax, int* m10,
                             int* m01) {
  // Per lane: u, and |u| (16 for the duplicate u = 0, never inside a row).
  const cv::v_int16x8 u_lanes[4] = {
      cv::v_int16x8(-15, -14, -13, -12, -11, -10, -9, -8),
      cv::v_int16x8(-7, -6, -5, -4, -3, -2, -1, 0),
      cv::v_int16x8(0, 1, 2, 3, 4, 5, 6, 7),
      cv::v_int16x8(8, 9, 10, 11, 12, 13, 14, 15)};
  const cv::v_int16x8 abs_u_lanes[4] = {
      cv::v_int16x8(15, 14, 13, 12, 11, 10, 9, 8),
      cv::v_int16x8(7, 6, 5, 4, 3, 2, 1, 0),
      cv::v_int16x8(16, 1, 2, 3, 4, 5, 6, 7),
      cv::v_int16x8(8, 9, 10, 11, 12, 13, 14, 15)};
  // Row r of the patch as four vectors of eight 16-bit pixels, in lane order.
  auto load_row = [center, step](int r, cv::v_int16x8 out[4]) {
    const uint8_t* row = center + r * step;
    cv::v_uint16x8 lo, hi;
    cv::v_expand(cv::v_load(row - 15), lo, hi);
    out[0] = cv::v_reinterpret_as_s16(lo);
    out[1] = cv::v_reinterpret_as_s16(hi);
    cv::v_expand(cv::v_load(row), lo, hi);
    out[2] = cv::v_reinterpret_as_s16(lo);
    out[3] = cv::v_reinterpret_as_s16(hi);
  };
  cv::v_int32x4 acc10 = cv::v_setzero_s32();
  cv::v_int32x4 acc01 = cv::v_setzero_s32();
  cv::v_int16x8 below[4], above[4];
  load_row(0, below);
  for (int k = 0; k < 4; ++k) {
    const cv::v_int16x8 inside = abs_u_lanes[k] <= cv::v_setall_s16(15);
    acc10 += cv::v_dotprod(below[k], u_lanes[k] & inside);
  }
  for (int v = 1; v <= 15; ++v) {
    load_row(v, below);
    load_row(-v, above);
    const cv::v_int16x8 half_width =
        cv::v_setall_s16(static_cast<int16_t>(umax[v]));
    const cv::v_int16x8 weight_v = cv::v_setall_s16(static_cast<int16_t>(v));
    for (int k = 0; k < 4; ++k) {
      const cv::v_int16x8 inside = abs_u_lanes[k] <= half_width;
      // Sums <= 510 and differences fit int16; the products (<= 15 * 510)
      // and their pairwise sums fit int32.
      acc10 += cv::v_dotprod(below[k] + above[k], u_lanes[k] & inside);
      acc01 += cv::v_dotprod(below[k] - above[k], weight_v & inside);
    }
  }
  *m10 = cv::v_reduce_sum(acc10);
  *m01 = cv::v_reduce_sum(acc01);
}
#endif

}  // namespace

bool OrbOptions::Check() const {
  return num_features > 0 && num_levels >= 1 && scale_factor > 1.0 &&
         fast_threshold > 0 && fast_threshold <= kMaxFastThreshold &&
         min_fast_threshold > 0 && min_fast_threshold <= fast_threshold &&
         edge_threshold >= kMinEdgeThreshold && cell_size >= 8;
}

std::vector<double> PyramidScaleFactors(int num_levels, double scale_factor) {
  THROW_CHECK_GE(num_levels, 1);
  std::vector<double> scales(num_levels, 1.0);
  for (int l = 1; l < num_levels; ++l) {
    scales[l] = scales[l - 1] * scale_factor;
  }
  return scales;
}

void DetectFastCorners(const cv::Mat& level, const cv::Rect& region,
                       const OrbOptions& options,
                       std::vector<FastCorner>* corners) {
  THROW_CHECK(corners != nullptr);
  THROW_CHECK_EQ(level.type(), CV_8UC1);
  DetectScratch scratch;
  DetectFastCorners(level, region, options, &scratch, corners);
}

void DetectFastOnRect(const cv::Mat& level, const cv::Rect& rect, int threshold,
                      std::vector<FastCorner>* corners, SimdCode code) {
  THROW_CHECK(corners != nullptr);
  THROW_CHECK_EQ(level.type(), CV_8UC1);
  THROW_CHECK(threshold >= 0 && threshold <= kMaxFastThreshold);
  corners->clear();
  if (rect.width <= 0 || rect.height <= 0) return;
  THROW_CHECK((cv::Rect(kFastRadius, kFastRadius, level.cols - 2 * kFastRadius,
                        level.rows - 2 * kFastRadius) &
               rect) == rect);
  ByteBuffer scores;
  FastOnRect(level, rect, threshold, code == SimdCode::kBest && CpuHasAvx2(),
             &scores, corners);
}

std::vector<int> CircularPatchHalfWidths(int radius) {
  THROW_CHECK_GE(radius, 1);
  // Rows below 45 degrees come from the circle equation; the rows above are
  // filled by mirroring about the diagonal, so that the patch is exactly
  // symmetric (rotating it by 90 degrees gives the same pixel set).
  std::vector<int> umax(radius + 1, 0);
  const double r2 = static_cast<double>(radius) * radius;
  const int v_low =
      static_cast<int>(std::floor(radius * std::sqrt(2.0) / 2 + 1));
  const int v_high = static_cast<int>(std::ceil(radius * std::sqrt(2.0) / 2));
  for (int v = 0; v <= std::min(v_low, radius); ++v) {
    umax[v] = static_cast<int>(std::lround(std::sqrt(r2 - v * v)));
  }
  // Upper rows mirror the lower ones about the diagonal: walking up from
  // the top row, each takes the index of the next lower row at which the
  // half width steps down.
  for (int v = radius, v0 = 0; v >= v_high; --v) {
    while (umax[v0] == umax[v0 + 1]) ++v0;
    umax[v] = v0;
    ++v0;
  }
  return umax;
}

float IntensityCentroidAngle(const cv::Mat& level, int x, int y,
                             const std::vector<int>& umax, SimdCode code) {
  const int radius = static_cast<int>(umax.size()) - 1;
  const int step = static_cast<int>(level.step1());
  const uint8_t* center = level.ptr<uint8_t>(y) + x;
  // Integer moments, exact whichever way they are summed: int suffices
  // (|m10|, |m01| < 255 * 15 * 31 * 31).
  int m10 = 0;
  int m01 = 0;
#ifdef SLAMDB_FAST_AVX2
  if (radius == kOrientationPatchRadius && code == SimdCode::kBest &&
      CpuHasAvx2()) {
    CentroidMomentsRadius15Avx2(center, step, umax.data(), &m10, &m01);
  } else
#endif
#if CV_SIMD128
      if (radius == kOrientationPatchRadius) {
    CentroidMomentsRadius15(center, step, umax, &m10, &m01);
  } else
#endif
  {
    for (int u = -radius; u <= radius; ++u) m10 += u * center[u];
    for (int v = 1; v <= radius; ++v) {
      const int d = umax[v];
      int row_diff = 0;
      for (int u = -d; u <= d; ++u) {
        const int below = center[u + v * step];
        const int above = center[u - v * step];
        row_diff += below - above;
        m10 += u * (below + above);
      }
      m01 += v * row_diff;
    }
  }
  double angle =
      std::atan2(static_cast<double>(m01), static_cast<double>(m10)) * 180.0 /
      CV_PI;
  if (angle < 0) angle += 360.0;
  float result = static_cast<float>(angle);
  if (result >= 360.f) result = 0.f;
  return result;
}

void ComputeOrbDescriptor(const cv::Mat& smoothed, int x, int y,
                          float angle_deg, uint8_t* descriptor, SimdCode code) {
  // Float arithmetic and rounding as in OpenCV's ORB, so that the same
  // keypoint gives the same bits as cv::ORB::compute.
  const float angle = angle_deg * static_cast<float>(CV_PI / 180.0);
  const float a = std::cos(angle);
  const float b = std::sin(angle);
  const int step = static_cast<int>(smoothed.step);
  const uint8_t* center = smoothed.ptr<uint8_t>(y) + x;
  // Offsets of all 512 rotated sample points first, then the 256
  // comparisons. The rotation is most of the cost when done one point at a
  // time (the compiler does not vectorize cvRound), so it runs four points
  // per instruction: the same float products and differences, and
  // v_round rounds to nearest even exactly as cvRound does. The offset
  // dy * step + dx is one v_dotprod of (dx, dy) pairs, as int16, with
  // (1, step): SSE2 has no 32-bit multiply (OpenCV emulates it with
  // shuffles). The rotated points lie within 19 pixels, so int16 holds
  // them, and the step when it is below 2^15.
  const PatternPoints& pattern = Pattern();
  alignas(32) int offset[kPatternSamples];
  int i = 0;
#ifdef SLAMDB_FAST_AVX2
  if (code == SimdCode::kBest && CpuHasAvx2()) {
    RotatedOffsetsAvx2(pattern.x, pattern.y, a, b, step, offset);
    i = kPatternSamples;
  }
#endif
#if CV_SIMD128
  const cv::v_float32x4 va = cv::v_setall_f32(a);
  const cv::v_float32x4 vb = cv::v_setall_f32(b);
  if (step <= 32767) {
    const cv::v_int16x8 weights = cv::v_int16x8(
        1, static_cast<int16_t>(step), 1, static_cast<int16_t>(step), 1,
        static_cast<int16_t>(step), 1, static_cast<int16_t>(step));
    for (; i + 8 <= kPatternSamples; i += 8) {
      const cv::v_float32x4 px0 = cv::v_load(pattern.x + i);
      const cv::v_float32x4 py0 = cv::v_load(pattern.y + i);
      const cv::v_float32x4 px1 = cv::v_load(pattern.x + i + 4);
      const cv::v_float32x4 py1 = cv::v_load(pattern.y + i + 4);
      const cv::v_int16x8 dx = cv::v_pack(cv::v_round(px0 * va - py0 * vb),
                                          cv::v_round(px1 * va - py1 * vb));
      const cv::v_int16x8 dy = cv::v_pack(cv::v_round(px0 * vb + py0 * va),
                                          cv::v_round(px1 * vb + py1 * va));
      cv::v_int16x8 pairs0, pairs1;
      cv::v_zip(dx, dy, pairs0, pairs1);
      cv::v_store(offset + i, cv::v_dotprod(pairs0, weights));
      cv::v_store(offset + i + 4, cv::v_dotprod(pairs1, weights));
    }
  }
  const cv::v_int32x4 vstep = cv::v_setall_s32(step);
  for (; i + 4 <= kPatternSamples; i += 4) {
    const cv::v_float32x4 px = cv::v_load(pattern.x + i);
    const cv::v_float32x4 py = cv::v_load(pattern.y + i);
    const cv::v_int32x4 ix = cv::v_round(px * va - py * vb);
    const cv::v_int32x4 iy = cv::v_round(px * vb + py * va);
    cv::v_store(offset + i, iy * vstep + ix);
  }
#endif
  for (; i < kPatternSamples; ++i) {
    const float px = pattern.x[i];
    const float py = pattern.y[i];
    offset[i] = cvRound(px * b + py * a) * step + cvRound(px * a - py * b);
  }
#if CV_SIMD128
  // The two samples of every test gathered (no gather instruction in SSE2),
  // then 16 tests per comparison: lane l of block j is test 16 j + l, bit
  // l % 8 of byte 2 j + l / 8, which is the sign mask's bit order.
  alignas(16) uint8_t first[internal::kOrbPatternTests];
  alignas(16) uint8_t second[internal::kOrbPatternTests];
  for (int t = 0; t < internal::kOrbPatternTests; ++t) {
    first[t] = center[offset[2 * t]];
    second[t] = center[offset[2 * t + 1]];
  }
  for (int j = 0; j < internal::kOrbPatternTests / 16; ++j) {
    const cv::v_uint8x16 f = cv::v_load(first + 16 * j);
    const cv::v_uint8x16 s = cv::v_load(second + 16 * j);
    // first < second exactly when second - first does not saturate to 0.
    const unsigned bits =
        static_cast<unsigned>(cv::v_signmask((s - f) != cv::v_setzero_u8()));
    descriptor[2 * j] = static_cast<uint8_t>(bits & 0xff);
    descriptor[2 * j + 1] = static_cast<uint8_t>(bits >> 8);
  }
#else
  for (int byte = 0; byte < kDescriptorBytes; ++byte) {
    const int* o = offset + 16 * byte;
    unsigned value = 0;
    for (int bit = 0; bit < 8; ++bit) {
      const bool set = center[o[2 * bit]] < center[o[2 * bit + 1]];
      value |= static_cast<unsigned>(set) << bit;
    }
    descriptor[byte] = static_cast<uint8_t>(value);
  }
#endif
}

OrbExtractor::OrbExtractor(const OrbOptions& options) : options_(options) {
  THROW_CHECK(options_.Check());
  const int num_levels = options_.num_levels;
  scale_factors_ = PyramidScaleFactors(num_levels, options_.scale_factor);
  inv_scale_factors_.resize(num_levels);
  level_sigma2_.resize(num_levels);
  inv_level_sigma2_.resize(num_levels);
  for (int l = 0; l < num_levels; ++l) {
    inv_scale_factors_[l] = 1.0 / scale_factors_[l];
    level_sigma2_[l] = scale_factors_[l] * scale_factors_[l];
    inv_level_sigma2_[l] = 1.0 / level_sigma2_[l];
  }

  // Level l gets num_features * f^l (1 - f) / (1 - f^L), f = 1/scale_factor.
  features_per_level_.assign(num_levels, 0);
  const double f = 1.0 / options_.scale_factor;
  double share = options_.num_features * (1.0 - f) /
                 (1.0 - std::pow(f, static_cast<double>(num_levels)));
  int assigned = 0;
  for (int l = 0; l + 1 < num_levels; ++l) {
    features_per_level_[l] = static_cast<int>(std::lround(share));
    assigned += features_per_level_[l];
    share *= f;
  }
  features_per_level_[num_levels - 1] =
      std::max(options_.num_features - assigned, 0);

  umax_ = CircularPatchHalfWidths(kOrientationPatchRadius);
}

void OrbExtractor::Extract(const cv::Mat& grey, const Camera& camera,
                           std::vector<Keypoint>* keypoints,
                           std::vector<uint8_t>* descriptors) const {
  THROW_CHECK(keypoints != nullptr);
  THROW_CHECK(descriptors != nullptr);
  THROW_CHECK_EQ(grey.type(), CV_8UC1);
  THROW_CHECK_MSG(camera.fx > 0 && camera.fy > 0,
                  "camera intrinsics not set");
  keypoints->clear();
  descriptors->clear();
  const int edge = options_.edge_threshold;

  // One allocation per buffer for the whole pyramid: level l > 0 lives in a
  // view into pyramid[l % 2] (resize reads level l - 1 from the other one)
  // and every level is smoothed into a view into smooth_buffer. Each view has
  // exactly its level's size, so cv::resize and sepFilter2D write into it
  // instead of allocating.
  cv::Mat pyramid[2];
  cv::Mat smooth_buffer;
  const cv::Mat kernel = BlurKernel();
  DetectScratch scratch;
  QuadtreeScratch quadtree;
  std::vector<FastCorner> corners, kept;

  cv::Mat level = grey;
  for (int l = 0; l < options_.num_levels; ++l) {
    if (l > 0) {
      const cv::Size size(
          static_cast<int>(std::lround(grey.cols * inv_scale_factors_[l])),
          static_cast<int>(std::lround(grey.rows * inv_scale_factors_[l])));
      if (size.width <= 2 * edge || size.height <= 2 * edge) break;
      cv::Mat& buffer = pyramid[l % 2];
      if (buffer.empty()) buffer.create(grey.size(), CV_8UC1);
      cv::Mat smaller = buffer(cv::Rect(cv::Point(0, 0), size));
      cv::resize(level, smaller, size, 0, 0, cv::INTER_LINEAR);
      level = smaller;
    }
    const int x0 = edge, y0 = edge;
    const int x1 = level.cols - edge, y1 = level.rows - edge;
    if (x1 <= x0 || y1 <= y0) break;

    DetectFastCorners(level, cv::Rect(x0, y0, x1 - x0, y1 - y0), options_,
                      &scratch, &corners);
    DistributeQuadtree(corners, x0, y0, x1, y1, features_per_level_[l],
                       &quadtree, &kept);
    if (kept.empty()) continue;

    if (smooth_buffer.empty()) smooth_buffer.create(grey.size(), CV_8UC1);
    cv::Mat smoothed = smooth_buffer(cv::Rect(0, 0, level.cols, level.rows));
    SmoothLevel(level, kernel, &smoothed);
    // Pixel-centre mapping of the resize chain back to level 0: every
    // cv::resize maps x to (x + 0.5) * ratio - 0.5, so the chain telescopes
    // to the level-0 / level-l size ratio. (ORB-SLAM's x * scale is off by
    // (scale - 1) / 2 pixels, 1.3 px at level 7.)
    const double ratio_x = static_cast<double>(grey.cols) / level.cols;
    const double ratio_y = static_cast<double>(grey.rows) / level.rows;
    const size_t first = keypoints->size();
    descriptors->resize((first + kept.size()) * kDescriptorBytes);
    for (size_t i = 0; i < kept.size(); ++i) {
      const FastCorner& c = kept[i];
      Keypoint kp;
      kp.angle_deg = IntensityCentroidAngle(level, c.x, c.y, umax_);
      kp.octave = l;
      kp.raw_u = static_cast<float>((c.x + 0.5) * ratio_x - 0.5);
      kp.raw_v = static_cast<float>((c.y + 0.5) * ratio_y - 0.5);
      const Eigen::Vector2d undistorted =
          camera.ImageToUndistorted(Eigen::Vector2d(kp.raw_u, kp.raw_v));
      kp.u = static_cast<float>(undistorted.x());
      kp.v = static_cast<float>(undistorted.y());
      ComputeOrbDescriptor(smoothed, c.x, c.y, kp.angle_deg,
                           descriptors->data() + (first + i) * kDescriptorBytes);
      keypoints->push_back(kp);
    }
  }
}

}  // namespace slamdb
