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

// Every keyframe of the map as a node: `original` its pose in `before` when
// listed there, else as it is now; `poses` (the start) as it is now.
Graph MapGraph(const Map& map,
               const std::unordered_map<frame_t, Rigid3d>& before = {}) {
  Graph g;
  g.ids = map.KeyframeIds();
  for (size_t k = 0; k < g.ids.size(); ++k) {
    g.index[g.ids[k]] = static_cast<int>(k);
    const Rigid3d& now = map.keyframe(g.ids[k]).cam_from_world;
    auto it = before.find(g.ids[k]);
    g.original.push_back(Sim3d::FromRigid(it != before.end() ? it->second : now));
    g.poses.push_back(Sim3d::FromRigid(now));
  }
  return g;
}

// Writes the graph's poses (those of `moved` only, unless it is empty) and
// moves each point whose first observing keyframe is written with it:
// `consistent[k]` is the pose of keyframe k the point's position agrees with.
// The viewing directions and distance ranges of the points a written
// keyframe observes follow.
void ApplyGraph(const Graph& g, const std::vector<Sim3d>& consistent,
                const std::set<frame_t>& moved, MapEditor* editor) {
  const Map& map = editor->map();
  const auto writes = [&](frame_t id) { return moved.empty() || moved.count(id) > 0; };
  std::vector<point3d_t> follow, touched;
  for (const auto& [id, point] : map.points()) {
    if (point.observations.empty()) continue;
    if (writes(point.observations.begin()->first)) follow.push_back(id);
    for (const auto& [kf, idx] : point.observations) {
      if (writes(kf)) {
        touched.push_back(id);
        break;
      }
    }
  }
  std::sort(follow.begin(), follow.end());
  std::sort(touched.begin(), touched.end());
  for (point3d_t pid : follow) {
    const MapPoint& point = map.point(pid);
    const int ref = g.index.at(point.observations.begin()->first);
    editor->SetPointPosition(pid, g.poses[ref].Inverse() * (consistent[ref] * point.position));
  }
  for (size_t k = 0; k < g.ids.size(); ++k) {
    if (writes(g.ids[k])) editor->SetKeyframePose(g.ids[k], RigidOf(g.poses[k]));
  }
  for (point3d_t pid : touched) editor->UpdateNormalAndDepth(pid);
}

}  // namespace

LoopCorrectionReport CorrectLoop(const DetectedLoop& loop, const LoopCorrectionOptions& options,
                                 MapEditor* editor) {
  THROW_CHECK(options.Check());
  const Map& map = editor->map();
  THROW_CHECK(map.HasKeyframe(loop.keyframe_id) && map.HasKeyframe(loop.loop_keyframe_id));
  LoopCorrectionReport report;
  if (loop.num_inliers < options.min_inliers) return report;
  Graph g = MapGraph(map);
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
  ApplyGraph(g, g.original, /*moved=*/{}, editor);
  report.corrected = true;
  return report;
}

LoopCorrectionReport FollowWeldingWindow(const std::unordered_map<frame_t, Rigid3d>& before,
                                         const std::vector<frame_t>& free_ids,
                                         const LoopCorrectionOptions& options,
                                         MapEditor* editor) {
  THROW_CHECK(options.Check());
  const Map& map = editor->map();
  LoopCorrectionReport report;
  if (free_ids.empty()) return report;
  Graph g = MapGraph(map, before);
  const std::vector<Sim3d> current = g.poses;
  AddMapEdges(map, options.min_essential_weight, &g);
  const std::set<frame_t> free(free_ids.begin(), free_ids.end());
  std::vector<int> fixed;
  for (size_t k = 0; k < g.ids.size(); ++k) {
    if (free.count(g.ids[k]) == 0) fixed.push_back(static_cast<int>(k));
  }
  THROW_CHECK_MSG(!fixed.empty(), "every keyframe is free");
  report.keyframes = static_cast<int>(g.ids.size());
  report.edges = static_cast<int>(g.edges.size());
  report.moved_keyframes = static_cast<int>(free.size());
  report.pose_graph = OptimizePoseGraph(g.edges, fixed, options.pose_graph, &g.poses);
  if (!report.pose_graph.solved) return report;
  ApplyGraph(g, current, free, editor);
  report.corrected = true;
  return report;
}

}  // namespace slamdb
