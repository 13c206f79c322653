#include "synth/scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "synth/texture.h"
#include "util/check.h"

namespace slamdb {

namespace {

Eigen::Matrix3d YawMatrix(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

float SampleBilinear(const cv::Mat& img, double x, double y) {
  // Texel centres at integer + 0.5.
  x -= 0.5;
  y -= 0.5;
  const int max_x = img.cols - 1, max_y = img.rows - 1;
  x = std::clamp(x, 0.0, static_cast<double>(max_x));
  y = std::clamp(y, 0.0, static_cast<double>(max_y));
  const int x0 = std::min(static_cast<int>(x), std::max(max_x - 1, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(max_y - 1, 0));
  const int x1 = std::min(x0 + 1, max_x), y1 = std::min(y0 + 1, max_y);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const uint8_t* r0 = img.ptr<uint8_t>(y0);
  const uint8_t* r1 = img.ptr<uint8_t>(y1);
  const float top = r0[x0] + fx * (r0[x1] - r0[x0]);
  const float bottom = r1[x0] + fx * (r1[x1] - r1[x0]);
  return top + fy * (bottom - top);
}

// floor(log2(x) + 0.5) for x > 0, without log2 unless x is too near a
// rounding boundary to tell (log2 was 10% of the rendering time): with x =
// m 2^e, m in [0.5, 1), the result is e when m >= 2^-0.5 and e - 1 below.
// Away from 2^-0.5 by more than 1e-12 (relative) log2's error (under an ulp,
// 4e-15 at 2^30) cannot move log2(x) + 0.5 across an integer, so both give
// the same level; nearer, the formula itself decides.
int RoundedLog2(double x) {
  constexpr double kSqrtHalf = 0.70710678118654752440;
  int e = 0;
  const double m = std::frexp(x, &e);
  if (std::abs(m - kSqrtHalf) < 1e-12) {
    return static_cast<int>(std::floor(std::log2(x) + 0.5));
  }
  return m >= kSqrtHalf ? e : e - 1;
}

}  // namespace

Eigen::Vector3d SynthBox::ToLocal(const Eigen::Vector3d& world) const {
  return YawMatrix(yaw).transpose() * (world - center);
}

Eigen::Vector3d SynthBox::ToWorld(const Eigen::Vector3d& local) const {
  return YawMatrix(yaw) * local + center;
}

void FillBoxTextures(uint64_t seed, SynthBox* box) {
  for (int f = 0; f < 6; ++f) {
    const int axis = f / 2;
    const int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
    const int w = static_cast<int>(
        std::ceil(2 * box->half_size[u_axis] / box->texel_size));
    const int h = static_cast<int>(
        std::ceil(2 * box->half_size[v_axis] / box->texel_size));
    box->textures[f] =
        MakeProceduralTexture(std::max(w, 8), std::max(h, 8), MixSeed(seed, f));
  }
}

void SynthScene::AddBox(const SynthBox& box) {
  THROW_CHECK(box.half_size.minCoeff() > 0);
  THROW_CHECK_GT(box.texel_size, 0);
  Prepared p;
  p.world_from_box = YawMatrix(box.yaw);
  p.radius_squared = box.half_size.squaredNorm();
  for (int f = 0; f < 6; ++f) {
    const cv::Mat& tex = box.textures[f];
    THROW_CHECK_MSG(!tex.empty() && tex.type() == CV_8UC1,
                    "face " << f << " needs a CV_8UC1 texture");
    p.pyramids[f].push_back(tex);
    while (std::min(p.pyramids[f].back().cols, p.pyramids[f].back().rows) >=
           16) {
      cv::Mat down;
      cv::pyrDown(p.pyramids[f].back(), down);
      p.pyramids[f].push_back(down);
    }
  }
  boxes_.push_back(box);
  prepared_.push_back(std::move(p));
}

SynthScene::RayOrigin SynthScene::PrepareOrigin(const Eigen::Vector3d& origin) const {
  RayOrigin o;
  o.position = origin;
  o.to_center.reserve(boxes_.size());
  o.distance2.reserve(boxes_.size());
  o.local.reserve(boxes_.size());
  for (size_t b = 0; b < boxes_.size(); ++b) {
    const Eigen::Vector3d to_center = boxes_[b].center - origin;
    o.to_center.push_back(to_center);
    o.distance2.push_back(to_center.squaredNorm());
    o.local.push_back(-(prepared_[b].world_from_box.transpose() * to_center));
  }
  return o;
}

std::optional<RayHit> SynthScene::CastRay(const Eigen::Vector3d& origin,
                                          const Eigen::Vector3d& dir) const {
  return CastRay(PrepareOrigin(origin), dir);
}

std::optional<RayHit> SynthScene::CastRay(const RayOrigin& origin,
                                          const Eigen::Vector3d& dir) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kMinT = 1e-9;
  THROW_CHECK_EQ(origin.local.size(), boxes_.size());
  RayHit best;
  best.t = kInf;
  Eigen::Vector3d best_local;
  const double dir2 = dir.squaredNorm();
  for (size_t b = 0; b < boxes_.size(); ++b) {
    const SynthBox& box = boxes_[b];
    if (!box.inside) {
      // Cheap rejection: the ray misses the bounding sphere, or the box is
      // behind the origin or farther than the best hit so far.
      const double r2 = prepared_[b].radius_squared;
      const double along = origin.to_center[b].dot(dir);
      const double dist2 = origin.distance2[b];
      if (dist2 - along * along / dir2 > r2) continue;
      if (along < 0 && dist2 > r2) continue;
      if (std::isfinite(best.t)) {
        const double near = along / dir2 - std::sqrt(r2 / dir2);
        if (near > best.t) continue;
      }
    }
    const Eigen::Matrix3d& r = prepared_[b].world_from_box;
    const Eigen::Vector3d& o = origin.local[b];
    const Eigen::Vector3d d = r.transpose() * dir;
    double t_enter = -kInf, t_exit = kInf;
    int enter_face = -1, exit_face = -1;
    bool miss = false;
    for (int a = 0; a < 3; ++a) {
      const double h = box.half_size[a];
      if (std::abs(d[a]) < 1e-15) {
        if (std::abs(o[a]) > h) miss = true;
        continue;
      }
      const double inv = 1.0 / d[a];
      const double t_near = ((d[a] > 0 ? -h : h) - o[a]) * inv;
      const double t_far = ((d[a] > 0 ? h : -h) - o[a]) * inv;
      if (t_near > t_enter) {
        t_enter = t_near;
        enter_face = 2 * a + (d[a] > 0 ? 0 : 1);
      }
      if (t_far < t_exit) {
        t_exit = t_far;
        exit_face = 2 * a + (d[a] > 0 ? 1 : 0);
      }
    }
    if (miss || t_enter > t_exit) continue;
    const double t = box.inside ? t_exit : t_enter;
    const int face = box.inside ? exit_face : enter_face;
    if (face < 0 || t <= kMinT || t >= best.t) continue;
    best.t = t;
    best.box = static_cast<int>(b);
    best.face = face;
    best_local = o + t * d;
  }
  if (best.box < 0) return std::nullopt;
  const SynthBox& box = boxes_[best.box];
  const int axis = best.face / 2;
  const int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
  best.point = origin.position + best.t * dir;
  best.texel = {(best_local[u_axis] + box.half_size[u_axis]) / box.texel_size,
                (best_local[v_axis] + box.half_size[v_axis]) / box.texel_size};
  return best;
}

int SynthScene::LevelFor(const RayHit& hit, const Eigen::Vector3d& dir,
                         double footprint) const {
  const SynthBox& box = boxes_[hit.box];
  const Eigen::Vector3d normal =
      prepared_[hit.box].world_from_box.col(hit.face / 2);
  const double cos_incidence =
      std::max(std::abs(normal.dot(dir)) / dir.norm(), 0.05);
  // Geometric mean of the two footprint axes (one stretched by the tilt).
  const double texels = footprint / std::sqrt(cos_incidence) / box.texel_size;
  if (texels <= 1.0) return 0;
  const int level = RoundedLog2(texels);
  return std::min<int>(
      level,
      static_cast<int>(prepared_[hit.box].pyramids[hit.face].size()) - 1);
}

float SynthScene::Shade(const RayHit& hit, int level) const {
  if (hit.box < 0) return 0;
  const cv::Mat& tex = prepared_[hit.box].pyramids[hit.face][level];
  // 2^-level, exactly (std::ldexp's value; a table, as ldexp was 5% of
  // the rendering time).
  static const std::array<double, 32> kPowers = [] {
    std::array<double, 32> p{};
    for (int i = 0; i < 32; ++i) p[i] = std::ldexp(1.0, -i);
    return p;
  }();
  THROW_CHECK(level >= 0 && level < 32);
  const double scale = kPowers[level];
  return boxes_[hit.box].shade[hit.face] *
         SampleBilinear(tex, hit.texel.x() * scale, hit.texel.y() * scale);
}

bool SynthScene::IsFreeSpace(const Eigen::Vector3d& p, double margin) const {
  for (const SynthBox& box : boxes_) {
    const Eigen::Vector3d local = box.ToLocal(p).cwiseAbs();
    const bool within = (local.array() < box.half_size.array() - margin).all();
    const bool near = (local.array() < box.half_size.array() + margin).all();
    if (box.inside ? !within : near) return false;
  }
  return true;
}

SynthScene MakeRoomScene(uint64_t seed) {
  SynthScene scene;
  SynthBox room;
  room.center = {0, 0.5, 1.4};
  room.half_size = {3.0, 3.5, 1.4};
  room.inside = true;
  room.texel_size = 0.004;
  room.shade = {0.95f, 0.85f, 1.0f, 0.8f, 0.9f, 0.75f};
  FillBoxTextures(MixSeed(seed, 100), &room);
  scene.AddBox(room);
  struct Spec {
    Eigen::Vector3d center, half;
    double yaw;
  };
  // Boxes standing on the floor (z = half height), a column, a panel in
  // front of the back wall and a slab on a box, at 1.5 to 5 m from the path.
  const Spec specs[] = {
      {{-1.0, 2.6, 0.45}, {0.5, 0.45, 0.45}, 0.3},
      {{0.9, 2.0, 0.3}, {0.4, 0.35, 0.3}, -0.4},
      {{1.8, 3.2, 0.8}, {0.3, 0.3, 0.8}, 0.1},
      {{0.1, 3.55, 0.65}, {0.8, 0.05, 0.65}, 0.0},
      {{-2.3, 0.8, 0.5}, {0.4, 0.6, 0.5}, 0.0},
      {{2.3, -0.5, 0.35}, {0.35, 0.5, 0.35}, 0.25},
      {{-1.5, -2.5, 0.6}, {0.5, 0.3, 0.6}, -0.2},
      {{-1.0, 2.6, 0.93}, {0.7, 0.25, 0.03}, 0.5},
  };
  int i = 0;
  for (const Spec& s : specs) {
    SynthBox box;
    box.center = s.center;
    box.half_size = s.half;
    box.yaw = s.yaw;
    box.texel_size = 0.004;
    cv::RNG rng(MixSeed(seed, 200 + i));
    for (float& shade : box.shade) {
      shade = static_cast<float>(rng.uniform(0.65, 1.0));
    }
    FillBoxTextures(MixSeed(seed, 300 + i), &box);
    scene.AddBox(box);
    ++i;
  }
  return scene;
}

Rigid3d RoomCameraPose(double t) {
  const double w = 2 * M_PI / 12.0;
  const Eigen::Vector3d position(1.2 * std::sin(w * t),
                                 -0.8 + 0.7 * std::sin(2 * w * t),
                                 1.35 + 0.15 * std::sin(3 * w * t));
  const double yaw = -75.0 * M_PI / 180.0 * std::sin(w * t);
  const double pitch = -0.15 + 0.08 * std::sin(2.5 * w * t);
  const double roll = 0.05 * std::sin(1.7 * w * t);
  // Camera looking along world +y with z up: x -> x, y -> -z, z -> y.
  Eigen::Matrix3d base;
  base << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      base *
      Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()).toRotationMatrix() *
      Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return Rigid3d(Eigen::Quaterniond(r), position);
}

Rigid3d RoomLoopPose(double t, double period_s) {
  const double a = 2 * M_PI * t / period_s;
  const Eigen::Vector3d outward(std::sin(a), -std::cos(a), 0);
  const Eigen::Vector3d position = Eigen::Vector3d(0, 0.5, 1.35) + 0.8 * outward;
  // Camera looking along world +y with z up (as RoomCameraPose), turned to
  // look along `outward`.
  Eigen::Matrix3d base;
  base << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(a + M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix() * base *
      Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return Rigid3d(Eigen::Quaterniond(r), position);
}

SceneRenderer::SceneRenderer(const SynthScene* scene, const Camera& camera,
                             const RenderOptions& options)
    : scene_(scene), camera_(camera), options_(options) {
  THROW_CHECK(scene != nullptr);
  THROW_CHECK(options.Check());
  THROW_CHECK_MSG(camera.Validate().empty(), camera.Validate());
  const int ss = options.supersampling;
  const int w = camera.width, h = camera.height;
  rays_.resize(static_cast<size_t>(w) * h * ss * ss);
  footprint_.resize(static_cast<size_t>(w) * h);
  size_t k = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      for (int sy = 0; sy < ss; ++sy) {
        for (int sx = 0; sx < ss; ++sx) {
          const Eigen::Vector2d px(u + (sx + 0.5) / ss - 0.5,
                                   v + (sy + 0.5) / ss - 0.5);
          rays_[k++] = camera.ImageToNormalized(px).cast<float>();
        }
      }
      // Size of one sample in normalized units, from the local Jacobian.
      const Eigen::Vector2d n0 = camera.ImageToNormalized({u - 0.5, v + 0.0});
      const Eigen::Vector2d n1 = camera.ImageToNormalized({u + 0.5, v + 0.0});
      footprint_[static_cast<size_t>(v) * w + u] =
          static_cast<float>((n1 - n0).norm() / ss);
    }
  }
}

cv::Mat SceneRenderer::Render(const Rigid3d& world_from_cam) const {
  const int ss = options_.supersampling;
  const int w = camera_.width, h = camera_.height;
  const Eigen::Matrix3d r = world_from_cam.rotation.toRotationMatrix();
  const SynthScene::RayOrigin prepared = scene_->PrepareOrigin(world_from_cam.translation);
  cv::Mat image(h, w, CV_8UC1);
  const float inv_samples = 1.0f / (ss * ss);
  size_t k = 0;
  for (int v = 0; v < h; ++v) {
    uint8_t* row = image.ptr<uint8_t>(v);
    for (int u = 0; u < w; ++u) {
      const double footprint = footprint_[static_cast<size_t>(v) * w + u];
      float sum = 0;
      for (int s = 0; s < ss * ss; ++s, ++k) {
        const Eigen::Vector3d dir =
            r * Eigen::Vector3d(rays_[k].x(), rays_[k].y(), 1.0);
        const std::optional<RayHit> hit = scene_->CastRay(prepared, dir);
        if (!hit) continue;
        // A sample of normalized size f at ray parameter t spans t * f metres.
        const int level = scene_->LevelFor(*hit, dir, footprint * hit->t);
        sum += scene_->Shade(*hit, level);
      }
      row[u] = cv::saturate_cast<uint8_t>(sum * inv_samples);
    }
  }
  return image;
}

}  // namespace slamdb
