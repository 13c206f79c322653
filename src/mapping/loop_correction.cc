#include "mapping/loop_correction.h"

#include <algorithm>
#include <iterator>
#include <set>
#include <unordered_map>

#include "util/check.h"

namespace slamdb {
namespace {

Rigid3d RigidOf(const Sim3d& s) {
  return Rigid3d(s.rotation, s.translation / s.scale);
}

struct Graph {
  std::vector<frame_t> ids;
  std::unordered_map<frame_t, int> index;
  std::vector<Sim3d> original;
  std::vector<Sim3d> poses;
  std::vector<PoseGraphEdge> edges;
  std::set<std::pair<int, int>> linked;

  void Link(int i, int j, const Sim3d& i_from_j) {
    if (i == j || !linked.insert({std::min(i, j), std::max(i, j)}).second) return;
    edges.push_back({i, j, i_from_j, 1.0});
  }
  void LinkOriginal(int i, int j) { Link(i, j, original[i] * original[j].Inverse()); }
};

// Odometry edges from the map as it is: each keyframe to its best covisible
// older keyframe (a spanning tree), and strong covisibility.
void AddMapEdges(const Map& map, int min_weight, Graph* g) {
  for (size_t k = 0; k < g->ids.size(); ++k) {
    const auto covisible = map.Covisible(g->ids[k]);
    bool parent = false;
    for (const auto& [id, shared] : covisible) {
      const int j = g->index.at(id);
      if (!parent && id < g->ids[k]) {
        g->LinkOriginal(static_cast<int>(k), j);
        parent = true;
      }
      if (shared >= min_weight) g->LinkOriginal(static_cast<int>(k), j);
    }
  }
}

}  // namespace

LoopCorrectionReport CorrectLoop(const DetectedLoop& loop, const LoopCorrectionOptions& options,
                                 MapEditor* editor) {
  THROW_CHECK(options.Check());
  const Map& map = editor->map();
  THROW_CHECK(map.HasKeyframe(loop.keyframe_id) && map.HasKeyframe(loop.loop_keyframe_id));
  LoopCorrectionReport report;
  if (loop.num_inliers < options.min_inliers) return report;
  Graph g;
  g.ids = map.KeyframeIds();
  for (size_t k = 0; k < g.ids.size(); ++k) {
    g.index[g.ids[k]] = static_cast<int>(k);
    g.original.push_back(Sim3d::FromRigid(map.keyframe(g.ids[k]).cam_from_world));
  }
  g.poses = g.original;
  const int K = g.index.at(loop.keyframe_id), L = g.index.at(loop.loop_keyframe_id);
  const std::vector<frame_t> loop_side = CovisibilityGroup(map, loop.loop_keyframe_id);
  const std::vector<frame_t> keyframe_side = CovisibilityGroup(map, loop.keyframe_id);
  std::vector<frame_t> new_side;
  std::set_difference(keyframe_side.begin(), keyframe_side.end(), loop_side.begin(),
                      loop_side.end(), std::back_inserter(new_side));
  // The new side where the loop puts it.
  const Sim3d corrected_k = loop.keyframe_from_loop_keyframe * g.original[L];
  for (frame_t id : new_side) {
    const int i = g.index.at(id);
    g.poses[i] = g.original[i] * g.original[K].Inverse() * corrected_k;
  }
  report.moved_keyframes = static_cast<int>(new_side.size());
  AddMapEdges(map, options.min_essential_weight, &g);
  const size_t map_edges = g.edges.size();
  for (frame_t a : new_side) {
    for (frame_t b : loop_side) {
      const int i = g.index.at(a), j = g.index.at(b);
      g.Link(i, j, g.poses[i] * g.original[j].Inverse());
    }
  }
  report.loop_edges = static_cast<int>(g.edges.size() - map_edges);
  report.edges = static_cast<int>(g.edges.size());
  report.keyframes = static_cast<int>(g.ids.size());
  report.pose_graph = OptimizePoseGraph(g.edges, {L}, options.pose_graph, &g.poses);
  if (!report.pose_graph.solved) return report;

  // The same scene points of both sides become one (the loop side's).
  for (const auto& [from, into] : loop.point_matches) {
    if (from == into || !map.HasPoint(from) || !map.HasPoint(into)) continue;
    editor->MergePoints(from, into);
    ++report.merged_points;
  }
  // Points follow their first observing keyframe.
  std::vector<point3d_t> point_ids;
  for (const auto& [id, point] : map.points()) point_ids.push_back(id);
  std::sort(point_ids.begin(), point_ids.end());
  for (point3d_t pid : point_ids) {
    const MapPoint& point = map.point(pid);
    if (point.observations.empty()) continue;
    const int ref = g.index.at(point.observations.begin()->first);
    editor->SetPointPosition(pid, g.poses[ref].Inverse() * (g.original[ref] * point.position));
  }
  for (size_t k = 0; k < g.ids.size(); ++k) {
    editor->SetKeyframePose(g.ids[k], RigidOf(g.poses[k]));
  }
  // Viewing directions and distance ranges follow the moved keyframes.
  for (point3d_t pid : point_ids) {
    if (!map.point(pid).observations.empty()) editor->UpdateNormalAndDepth(pid);
  }
  report.corrected = true;
  return report;
}

}  // namespace slamdb
