// Final poses of frames that follow keyframes. A tracked or recovered
// non-keyframe is linked to a keyframe by its pose relative to it; a
// keyframe culled from the map is linked in the same way to the surviving
// keyframe of its map nearest in frame id. At the end of a run every linked
// frame gets cam_from_world = cam_from_keyframe * (the keyframe's final
// pose), through the chain of culled keyframes, so that the trajectory
// follows every bundle adjustment of the map (ORB-SLAM3 writes its
// trajectory the same way: each frame relative to its reference keyframe, a
// culled keyframe relative to its parent).
//
// Without follow_every_move only corrections move the linked frames (a
// loop's pose graph and the global BA after it): a keyframe pose set as a
// local move re-bases its links, so each frame keeps the pose it had
// relative to the world until a correction moves the keyframe. Local BA
// refines keyframes a little and, where the scene moves (vamr_desk's board),
// deforms the older ones; a correction is a large, consistent move that
// tracking-time poses would miss.
//
// Thread-safe: the tracker, the mapper's deltas and the recovery worker call
// it from their threads.
#pragma once

#include <map>
#include <optional>
#include <utility>
#include <vector>

#include "geometry/rigid3.h"
#include "scene/types.h"
#include "util/mutex.h"

namespace slamdb {

class FramePoseLinks {
 public:
  // chain_culled_keyframes false: a culled keyframe keeps its last pose
  // (and so do the frames linked to it); nothing is written for it.
  // follow_every_move false: see above.
  explicit FramePoseLinks(bool chain_culled_keyframes, bool follow_every_move = true)
      : chain_culled_keyframes_(chain_culled_keyframes),
        follow_every_move_(follow_every_move) {}

  // How a keyframe pose came about.
  enum class Move {
    kLocal,       // a new keyframe, local or welding bundle adjustment
    kCorrection,  // a loop correction and the global BA after it
  };
  // The keyframe's latest pose.
  void SetKeyframePose(frame_t keyframe, map_t map, const Rigid3d& cam_from_world,
                       Move move = Move::kLocal);
  // The keyframe left its map: it follows the nearest surviving keyframe of
  // that map from now on (and keeps its last pose when there is none, or
  // without chain_culled_keyframes).
  void EraseKeyframe(frame_t keyframe);
  // Map `from` was merged into `into` through `into_from_from`: its
  // keyframes' poses move with it (the surviving ones get theirs from the
  // merge's delta too), links in its units scale with it (a link added in
  // the survivor's units before this call, by a tracker that already
  // followed the merge, does not).
  void MergeMap(map_t from, map_t into, const Sim3d& into_from_from);
  // `frame`'s pose is cam_from_keyframe * the keyframe's final pose;
  // `map` is the map in whose units cam_from_keyframe is (default: the
  // keyframe's map as of now).
  void AddFrameLink(frame_t frame, frame_t keyframe, const Rigid3d& cam_from_keyframe,
                    map_t map = kInvalidMapId);

  // The latest pose of a keyframe ever set, culled ones included.
  std::optional<Rigid3d> KeyframePose(frame_t keyframe) const;
  // Every linked frame and every culled keyframe that follows another with
  // its final pose.
  std::vector<std::pair<frame_t, Rigid3d>> FinalPoses() const;

 private:
  struct KeyframeEntry {
    map_t map = kInvalidMapId;
    Rigid3d cam_from_world;
    bool erased = false;
    // For an erased keyframe with a parent: the parent and the pose
    // relative to it.
    frame_t parent = kInvalidFrameId;
    Rigid3d cam_from_parent;
  };
  struct FrameLink {
    frame_t frame = kInvalidFrameId;
    frame_t keyframe = kInvalidFrameId;
    Rigid3d cam_from_keyframe;
    map_t map = kInvalidMapId;  // Whose units cam_from_keyframe is in.
  };

  // The final pose of a keyframe, through its chain of parents.
  Rigid3d FinalKeyframePose(frame_t keyframe) const REQUIRES(mutex_);
  // The links to `keyframe` and its culled children keep their poses while
  // it moves from `before` to `after`.
  void Rebase(frame_t keyframe, const Rigid3d& before, const Rigid3d& after)
      REQUIRES(mutex_);

  const bool chain_culled_keyframes_;
  const bool follow_every_move_;
  mutable Mutex mutex_;
  std::map<frame_t, KeyframeEntry> keyframes_ GUARDED_BY(mutex_);
  std::vector<FrameLink> frames_ GUARDED_BY(mutex_);
  // Without follow_every_move: indices into frames_, and the culled
  // keyframes whose parent each keyframe is.
  std::multimap<frame_t, size_t> links_by_keyframe_ GUARDED_BY(mutex_);
  std::multimap<frame_t, frame_t> children_ GUARDED_BY(mutex_);
};

}  // namespace slamdb
