#include "app/frame_pose_links.h"

#include "util/check.h"

namespace slamdb {

void FramePoseLinks::SetKeyframePose(frame_t keyframe, map_t map,
                                     const Rigid3d& cam_from_world, Move move) {
  MutexLock lock(&mutex_);
  const bool known = keyframes_.count(keyframe) > 0;
  KeyframeEntry& e = keyframes_[keyframe];
  if (map != kInvalidMapId) e.map = map;
  if (known && !follow_every_move_ && move == Move::kLocal) {
    Rebase(keyframe, e.cam_from_world, cam_from_world);
  }
  e.cam_from_world = cam_from_world;
}

void FramePoseLinks::Rebase(frame_t keyframe, const Rigid3d& before, const Rigid3d& after) {
  // cam_from_keyframe * before == new_cam_from_keyframe * after.
  const Rigid3d before_from_after = before * after.Inverse();
  auto [first, last] = links_by_keyframe_.equal_range(keyframe);
  for (auto it = first; it != last; ++it) {
    Rigid3d& link = frames_[it->second].cam_from_keyframe;
    link = link * before_from_after;
  }
  auto [child, end] = children_.equal_range(keyframe);
  for (; child != end; ++child) {
    KeyframeEntry& c = keyframes_.at(child->second);
    if (c.parent == keyframe) c.cam_from_parent = c.cam_from_parent * before_from_after;
  }
}

void FramePoseLinks::EraseKeyframe(frame_t keyframe) {
  MutexLock lock(&mutex_);
  auto it = keyframes_.find(keyframe);
  if (it == keyframes_.end() || it->second.erased) return;
  KeyframeEntry& e = it->second;
  e.erased = true;
  if (!chain_culled_keyframes_) return;
  // The nearest surviving keyframe of the same map, looking both ways.
  frame_t best = kInvalidFrameId;
  auto consider = [&](std::map<frame_t, KeyframeEntry>::const_iterator c) {
    if (c->second.erased || c->second.map != e.map) return false;
    const frame_t d = c->first > keyframe ? c->first - keyframe : keyframe - c->first;
    const frame_t best_d =
        best == kInvalidFrameId ? d + 1 : (best > keyframe ? best - keyframe : keyframe - best);
    if (d < best_d) best = c->first;
    return true;
  };
  for (auto c = std::next(it); c != keyframes_.end(); ++c) {
    if (consider(c)) break;
  }
  for (auto c = it; c != keyframes_.begin();) {
    --c;
    if (consider(c)) break;
  }
  if (best == kInvalidFrameId) return;
  e.parent = best;
  e.cam_from_parent = e.cam_from_world * keyframes_.at(best).cam_from_world.Inverse();
  if (!follow_every_move_) children_.emplace(best, keyframe);
}

void FramePoseLinks::AddFrameLink(frame_t frame, frame_t keyframe,
                                  const Rigid3d& cam_from_keyframe, map_t map) {
  MutexLock lock(&mutex_);
  if (map == kInvalidMapId) {
    auto it = keyframes_.find(keyframe);
    if (it != keyframes_.end()) map = it->second.map;
  }
  if (!follow_every_move_) links_by_keyframe_.emplace(keyframe, frames_.size());
  frames_.push_back({frame, keyframe, cam_from_keyframe, map});
}

void FramePoseLinks::MergeMap(map_t from, map_t into, const Sim3d& into_from_from) {
  MutexLock lock(&mutex_);
  for (auto& [id, e] : keyframes_) {
    if (e.map != from) continue;
    e.map = into;
    e.cam_from_world = MovePose(e.cam_from_world, into_from_from);
    e.cam_from_parent.translation *= into_from_from.scale;
  }
  for (FrameLink& link : frames_) {
    if (link.map != from) continue;
    link.map = into;
    link.cam_from_keyframe.translation *= into_from_from.scale;
  }
}

std::optional<Rigid3d> FramePoseLinks::KeyframePose(frame_t keyframe) const {
  MutexLock lock(&mutex_);
  auto it = keyframes_.find(keyframe);
  if (it == keyframes_.end()) return std::nullopt;
  return it->second.cam_from_world;
}

Rigid3d FramePoseLinks::FinalKeyframePose(frame_t keyframe) const {
  const KeyframeEntry* e = &keyframes_.at(keyframe);
  Rigid3d cam_from_current;  // Identity.
  // Parents were surviving when linked, so a chain only goes through
  // keyframes erased later: it ends, at most one step per keyframe.
  for (size_t steps = 0; e->erased && e->parent != kInvalidFrameId; ++steps) {
    THROW_CHECK_LT(steps, keyframes_.size());
    cam_from_current = cam_from_current * e->cam_from_parent;
    e = &keyframes_.at(e->parent);
  }
  return cam_from_current * e->cam_from_world;
}

std::vector<std::pair<frame_t, Rigid3d>> FramePoseLinks::FinalPoses() const {
  MutexLock lock(&mutex_);
  std::vector<std::pair<frame_t, Rigid3d>> out;
  for (const auto& [id, e] : keyframes_) {
    if (e.erased && e.parent != kInvalidFrameId) out.emplace_back(id, FinalKeyframePose(id));
  }
  for (const FrameLink& link : frames_) {
    if (!keyframes_.count(link.keyframe)) continue;
    out.emplace_back(link.frame, link.cam_from_keyframe * FinalKeyframePose(link.keyframe));
  }
  return out;
}

}  // namespace slamdb
