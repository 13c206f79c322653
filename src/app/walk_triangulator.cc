#include "app/walk_triangulator.h"

#include "mapping/triangulation_search.h"
#include "util/check.h"

namespace slamdb {

MappingPairTriangulator::MappingPairTriangulator(
    const MappingContext& context, const PointCreationOptions& options)
    : context_(context), options_(options) {
  THROW_CHECK(options_.Check());
}

std::vector<TriangulatedPair> MappingPairTriangulator::Triangulate(
    const Keyframe& a, const Keyframe& b, const PairBounds& bounds) const {
  TriangulationSearchOptions search = options_.search;
  search.max_disparity_px = bounds.max_disparity_px;
  search.min_depth = bounds.min_depth;
  std::vector<TriangulatedPair> out;
  for (const KeypointPair& pair : SearchForTriangulation(a, b, context_, search)) {
    const std::optional<Eigen::Vector3d> x = TriangulateKeypointPair(
        a, pair.idx1, b, pair.idx2, context_, options_);
    if (x) out.push_back({pair.idx1, pair.idx2, *x});
  }
  return out;
}

std::shared_ptr<const PairTriangulator> MakeWalkTriangulator(
    const Camera& camera, const std::vector<double>& scale_factors,
    const LocalMapperOptions& mapping) {
  return std::make_shared<MappingPairTriangulator>(
      MappingContext::Create(camera, scale_factors,
                             mapping.min_covisibility_weight),
      mapping.point_creation);
}

}  // namespace slamdb
