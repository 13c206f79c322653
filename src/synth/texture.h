// Procedural grey textures for the synthetic scenes and the "object"
// perturbation: layers of random rectangles, ellipses and strokes at several
// scales with varied grey levels. Corner-rich and non-periodic, so feature
// matching has plenty of distinct corners and no repeated pattern to confuse
// it.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>

namespace slamdb {

// A CV_8UC1 texture of `width` x `height` texels. The same arguments always
// give the same texels. Shape sizes range from about a quarter of the shorter
// side down to `min_feature_texels`.
cv::Mat MakeProceduralTexture(int width, int height, uint64_t seed,
                              int min_feature_texels = 8);

// Mixes a seed with a salt (SplitMix64): independent streams per face or
// frame from one user seed.
uint64_t MixSeed(uint64_t seed, uint64_t salt);

}  // namespace slamdb
