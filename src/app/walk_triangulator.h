// The recovery worker's step-3 triangulation (recovery::PairTriangulator)
// done with the map owner's own functions: SearchForTriangulation between the
// two views, then TriangulateKeypointPair's parallax, depth, reprojection and
// scale tests, with the options local mapping uses. Lives in app because
// recovery and mapping are siblings that do not include each other.
//
// Thread safety: Triangulate is const and pure.
#pragma once

#include <vector>

#include <memory>

#include "mapping/local_mapper.h"
#include "mapping/mapping_context.h"
#include "mapping/point_creation.h"
#include "recovery/recovery_worker.h"

namespace slamdb {

class MappingPairTriangulator : public PairTriangulator {
 public:
  // Throws CheckError if !options.Check().
  MappingPairTriangulator(const MappingContext& context,
                          const PointCreationOptions& options);

  std::vector<TriangulatedPair> Triangulate(
      const Keyframe& a, const Keyframe& b,
      const PairBounds& bounds) const override;

 private:
  const MappingContext context_;
  const PointCreationOptions options_;
};

// The triangulator of a run's camera, pyramid and mapping options.
std::shared_ptr<const PairTriangulator> MakeWalkTriangulator(
    const Camera& camera, const std::vector<double>& scale_factors,
    const LocalMapperOptions& mapping);

}  // namespace slamdb
