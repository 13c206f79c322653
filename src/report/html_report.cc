#include "report/html_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <utility>

#include "util/check.h"
#include "util/json.h"

namespace slamdb {
namespace {

// ---------------------------------------------------------------------------
// Formatting.

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// Coordinates in the SVGs: two decimals are sub-pixel.
std::string Px(double v) { return Fixed(v, 2); }

std::string Fixed(const std::optional<double>& v, int decimals) {
  return v ? Fixed(*v, decimals) : std::string("n/a");
}

// Shortest text that reads back exactly (as JsonWriter writes doubles).
std::string Exact(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return "";
  char buf[32];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof(buf), "%.*g", digits, *v);
    if (std::strtod(buf, nullptr) == *v) break;
  }
  return buf;
}

std::string Int(int64_t v) { return std::to_string(v); }

// Base64 of `values` as little-endian IEEE float32 (the 3-D view's arrays:
// a third of the text of decimals; JS reads them with a DataView).
std::string Float32Base64(const std::vector<float>& values) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<uint8_t> bytes;
  bytes.reserve(values.size() * 4);
  for (float v : values) {
    uint32_t u = 0;
    static_assert(sizeof(u) == sizeof(v));
    std::memcpy(&u, &v, sizeof(u));
    for (int b = 0; b < 4; ++b) bytes.push_back(static_cast<uint8_t>(u >> (8 * b)));
  }
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t n = (uint32_t{bytes[i]} << 16) |
                       (i + 1 < bytes.size() ? uint32_t{bytes[i + 1]} << 8 : 0) |
                       (i + 2 < bytes.size() ? uint32_t{bytes[i + 2]} : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[n & 63] : '=';
  }
  return out;
}

// "%g" of a tick value, without "-0".
std::string TickLabel(double v) {
  if (std::abs(v) < 1e-12) v = 0;
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%g", v);
  return buf;
}

// 1, 2 or 5 times a power of ten, about range / target.
double NiceStep(double range, int target) {
  if (!(range > 0)) return 1;
  const double raw = range / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double n = raw / magnitude;
  const double step = n < 1.5 ? 1 : n < 3 ? 2 : n < 7 ? 5 : 10;
  return step * magnitude;
}

// The smallest "nice" value >= v (at least 1).
double NiceCeil(double v) {
  if (!(v > 1)) return 1;
  const double step = NiceStep(v, 4);
  return std::ceil(v / step - 1e-9) * step;
}

// ---------------------------------------------------------------------------
// Colours and names.

const char* StatusName(FrameStatus s) { return ToString(s); }

constexpr const char* kMapPalette[] = {"#a6cee3", "#fdbf6f", "#cab2d6",
                                       "#b2df8a", "#ffff99", "#fb9a99",
                                       "#d9d9d9", "#ccebc5"};
constexpr const char* kNoMapColor = "#f2f2f2";
constexpr const char* kGroundTruthColor = "#9e9e9e";
constexpr const char* kTrackTimeColor = "#424242";
constexpr const char* kPointsCreatedColor = "#9e9e9e";
constexpr const char* kPointsKeptColor = "#212121";
constexpr const char* kViewPointColor = "#5f5f5f";

constexpr FrameStatus kStatuses[] = {FrameStatus::kTracked, FrameStatus::kRecovered,
                                     FrameStatus::kLost, FrameStatus::kUnrecoverable};
// Drawing order of the trajectory markers: losses on top.
constexpr FrameStatus kDrawOrder[] = {FrameStatus::kTracked, FrameStatus::kRecovered,
                                      FrameStatus::kUnrecoverable, FrameStatus::kLost};
constexpr FailureReason kReasons[] = {
    FailureReason::kNotInitialized, FailureReason::kNoParallax,
    FailureReason::kTooFewFeatures, FailureReason::kTooFewMatches,
    FailureReason::kTrackingFailed, FailureReason::kRelocalizationFailed,
    FailureReason::kUnreadableImage, FailureReason::kPnpFailed};
constexpr EventType kEvents[] = {EventType::kInit,           EventType::kReinit,
                                 EventType::kRelocalization, EventType::kLost,
                                 EventType::kRecoveryStart,  EventType::kRecoveryEnd,
                                 EventType::kResume,         EventType::kMapLoaded,
                                 EventType::kLoop,           EventType::kMerge};

bool IsPosed(FrameStatus s) {
  return s == FrameStatus::kTracked || s == FrameStatus::kRecovered;
}

// Events that change what the tracker does (drawn across the timeline).
bool IsTrackingEvent(EventType t) {
  return t == EventType::kInit || t == EventType::kReinit ||
         t == EventType::kRelocalization || t == EventType::kLost;
}

std::string Swatch(const char* color) {
  return std::string("<span class=\"sw\" style=\"background:") + color + "\"></span>";
}

// The legend of the loop and merge markers (spans, not SVGs: the page's
// SVGs are its plots).
std::string MarkerLegend() {
  return std::string("<b>markers</b> <span class=\"mksw mksw-loop\" style=\"background:") +
         EventColor(EventType::kLoop) +
         "\"></span>loop (at the new keyframe) <span class=\"mksw mksw-merge\" "
         "style=\"background:" +
         EventColor(EventType::kMerge) +
         "\"></span>merge (at the keyframe of the merged map; on the trajectory a dashed line "
         "to the keyframe it recognized)";
}

std::string Legend() {
  std::ostringstream s;
  s << "<div class=\"legend\"><b>status</b> ";
  for (FrameStatus st : kStatuses) s << Swatch(StatusColor(st)) << StatusName(st) << " ";
  s << "&nbsp; <b>tracker's reason</b> ";
  for (FailureReason r : kReasons) s << Swatch(ReasonColor(r)) << ToString(r) << " ";
  s << "&nbsp; <b>events</b> ";
  for (EventType e : kEvents) s << Swatch(EventColor(e)) << ToString(e) << " ";
  s << "&nbsp; " << MarkerLegend() << "</div>\n";
  return s.str();
}

// ---------------------------------------------------------------------------
// SVG building.

class Svg {
 public:
  Svg(double width, double height, const std::string& attributes) {
    s_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Px(width)
       << "\" height=\"" << Px(height) << "\" viewBox=\"0 0 " << Px(width) << ' '
       << Px(height) << "\" " << attributes << ">\n";
  }

  // `extra`: further attributes, already escaped; `title`: tooltip text.
  void Rect(double x, double y, double w, double h, const std::string& fill,
            const std::string& cls, const std::string& extra = "",
            const std::string& title = "") {
    s_ << "<rect";
    if (!cls.empty()) s_ << " class=\"" << cls << '"';
    s_ << " x=\"" << Px(x) << "\" y=\"" << Px(y) << "\" width=\"" << Px(w)
       << "\" height=\"" << Px(h) << "\" fill=\"" << fill << '"';
    if (!extra.empty()) s_ << ' ' << extra;
    if (title.empty()) {
      s_ << "/>\n";
    } else {
      s_ << "><title>" << HtmlEscape(title) << "</title></rect>\n";
    }
  }

  void Line(double x1, double y1, double x2, double y2, const std::string& stroke,
            double width, const std::string& cls, const std::string& extra = "",
            const std::string& title = "") {
    s_ << "<line";
    if (!cls.empty()) s_ << " class=\"" << cls << '"';
    s_ << " x1=\"" << Px(x1) << "\" y1=\"" << Px(y1) << "\" x2=\"" << Px(x2)
       << "\" y2=\"" << Px(y2) << "\" stroke=\"" << stroke << "\" stroke-width=\""
       << Px(width) << '"';
    if (!extra.empty()) s_ << ' ' << extra;
    if (title.empty()) {
      s_ << "/>\n";
    } else {
      s_ << "><title>" << HtmlEscape(title) << "</title></line>\n";
    }
  }

  void Polyline(const std::vector<std::pair<double, double>>& points,
                const std::string& stroke, double width, const std::string& cls) {
    if (points.size() < 2) return;
    s_ << "<polyline class=\"" << cls << "\" fill=\"none\" stroke=\"" << stroke
       << "\" stroke-width=\"" << Px(width) << "\" stroke-linejoin=\"round\" points=\"";
    for (size_t i = 0; i < points.size(); ++i) {
      if (i) s_ << ' ';
      s_ << Px(points[i].first) << ',' << Px(points[i].second);
    }
    s_ << "\"/>\n";
  }

  // A path of vertical bars "M x y0 V y1" (one per entry), e.g. a bar chart.
  void Bars(const std::vector<std::pair<double, std::pair<double, double>>>& bars,
            const std::string& stroke, double width, const std::string& cls) {
    if (bars.empty()) return;
    s_ << "<path class=\"" << cls << "\" fill=\"none\" stroke=\"" << stroke
       << "\" stroke-width=\"" << Px(width) << "\" d=\"";
    for (size_t i = 0; i < bars.size(); ++i) {
      if (i) s_ << ' ';
      s_ << 'M' << Px(bars[i].first) << ' ' << Px(bars[i].second.first) << 'V'
         << Px(bars[i].second.second);
    }
    s_ << "\"/>\n";
  }

  void Circle(double x, double y, double r, const std::string& fill,
              const std::string& stroke, const std::string& cls,
              const std::string& extra) {
    s_ << "<circle class=\"" << cls << "\" cx=\"" << Px(x) << "\" cy=\"" << Px(y)
       << "\" r=\"" << Px(r) << "\" fill=\"" << fill << '"';
    if (!stroke.empty()) s_ << " stroke=\"" << stroke << "\" stroke-width=\"1.5\"";
    if (!extra.empty()) s_ << ' ' << extra;
    s_ << "/>\n";
  }

  // `d`: path data; `title`: tooltip text.
  void Path(const std::string& d, const std::string& fill, const std::string& stroke,
            const std::string& cls, const std::string& extra, const std::string& title) {
    s_ << "<path class=\"" << cls << "\" d=\"" << d << "\" fill=\"" << fill << "\" stroke=\""
       << stroke << '"';
    if (!extra.empty()) s_ << ' ' << extra;
    s_ << "><title>" << HtmlEscape(title) << "</title></path>\n";
  }

  // anchor: "start", "middle" or "end".
  void Text(double x, double y, const std::string& text, const char* anchor,
            const std::string& cls = "", const std::string& extra = "") {
    s_ << "<text";
    if (!cls.empty()) s_ << " class=\"" << cls << '"';
    s_ << " x=\"" << Px(x) << "\" y=\"" << Px(y) << "\" text-anchor=\"" << anchor << '"';
    if (!extra.empty()) s_ << ' ' << extra;
    s_ << '>' << HtmlEscape(text) << "</text>\n";
  }

  void Raw(const std::string& markup) { s_ << markup; }

  std::string Finish() {
    s_ << "</svg>\n";
    return s_.str();
  }

 private:
  std::ostringstream s_;
};

// ---------------------------------------------------------------------------
// The frame axis shared by the overview and the timelines.

struct FrameAxis {
  double x0 = 0;     // Left edge of frame `first`.
  double width = 0;  // Of all frames.
  frame_t first = 0;
  frame_t count = 1;

  double dx() const { return width / static_cast<double>(count); }
  double X(frame_t id) const { return x0 + static_cast<double>(id - first) * dx(); }
  std::string DataAttributes() const {
    return "data-x0=\"" + Px(x0) + "\" data-dx=\"" + Exact(dx()) + "\"";
  }
};

FrameAxis MakeAxis(const std::vector<const ReportRun*>& runs, double x0, double width) {
  FrameAxis axis;
  axis.x0 = x0;
  axis.width = width;
  bool any = false;
  frame_t first = 0, last = 0;
  for (const ReportRun* r : runs) {
    if (r->frames.empty()) continue;
    if (!any || r->frames.front().frame_id < first) first = r->frames.front().frame_id;
    if (!any || r->frames.back().frame_id > last) last = r->frames.back().frame_id;
    any = true;
  }
  if (any) {
    axis.first = first;
    axis.count = last - first + 1;
  }
  return axis;
}

// Ticks and labels of the frame axis along y = `y`, grid lines up to `top`.
void DrawFrameAxis(const FrameAxis& axis, double top, double y, Svg* svg) {
  const double step = std::max(1.0, NiceStep(static_cast<double>(axis.count), 10));
  const frame_t istep = static_cast<frame_t>(step);
  const frame_t start = ((axis.first + istep - 1) / istep) * istep;
  for (frame_t f = start; f < axis.first + axis.count; f += istep) {
    const double x = axis.X(f);
    svg->Line(x, top, x, y, "#e0e0e0", 0.5, "grid");
    svg->Line(x, y, x, y + 4, "#616161", 1, "tick");
    svg->Text(x, y + 15, Int(f), "middle", "axis");
  }
  svg->Line(axis.x0, y, axis.x0 + axis.width, y, "#616161", 1, "axis");
  svg->Text(axis.x0 + axis.width, y + 28, "frame", "end", "axis");
}

// One status band: consecutive frames of equal status and reasons merged
// into one rect (class "st st-STATUS", tooltip with the frame range).
void DrawStatusBand(const ReportRun& run, const FrameAxis& axis, double y, double h,
                    const std::string& label, Svg* svg) {
  const std::vector<ReportFrame>& frames = run.frames;
  for (size_t i = 0; i < frames.size();) {
    size_t j = i + 1;
    const FailureReason tracker = TrackerReason(frames[i]);
    while (j < frames.size() && frames[j].status == frames[i].status &&
           frames[j].reason == frames[i].reason && TrackerReason(frames[j]) == tracker &&
           frames[j].frame_id == frames[j - 1].frame_id + 1) {
      ++j;
    }
    const ReportFrame& a = frames[i];
    const ReportFrame& b = frames[j - 1];
    std::string title = label + (label.empty() ? "" : ": ") +
                        (a.frame_id == b.frame_id ? "frame " + Int(a.frame_id)
                                                  : "frames " + Int(a.frame_id) + "-" +
                                                        Int(b.frame_id)) +
                        " (" + Int(static_cast<int64_t>(j - i)) + "): " + StatusName(a.status);
    if (tracker != FailureReason::kNone) title += ", tracker: " + std::string(ToString(tracker));
    if (a.reason != FailureReason::kNone && a.reason != tracker) {
      title += ", " + std::string(ToString(a.reason));
    }
    svg->Rect(axis.X(a.frame_id), y, axis.dx() * static_cast<double>(j - i), h,
              StatusColor(a.status), std::string("st st-") + StatusName(a.status),
              "data-first=\"" + Int(a.frame_id) + "\" data-last=\"" + Int(b.frame_id) + "\"",
              title);
    i = j;
  }
}

// ---------------------------------------------------------------------------
// Loop and merge markers (trajectory plots and timelines).

struct EventMarker {
  EventType type = EventType::kLoop;  // kLoop or kMerge.
  frame_t frame_id = kInvalidFrameId;
  frame_t other_frame_id = kInvalidFrameId;  // A merge's into_keyframe_id.
  std::string title;
};

std::string MergeText(const MapMergeRecord& m) {
  return "map " + Int(m.from_map_id) + " \u2192 " + Int(m.into_map_id) + " at frame " +
         Int(m.frame_id) + " (scale " + Fixed(m.into_from_from.scale, 4) + ")";
}

// The run's loop events and merges, in that order.
std::vector<EventMarker> LoopAndMergeMarkers(const ReportRun& run) {
  std::vector<EventMarker> markers;
  for (const EventRecord& e : run.events) {
    if (e.type != EventType::kLoop || e.frame_id == kInvalidFrameId) continue;
    std::string title = "loop at frame " + Int(e.frame_id);
    if (e.map_id != kInvalidMapId) title += ", map " + Int(e.map_id);
    if (!e.detail.empty()) title += ": " + e.detail;
    markers.push_back({EventType::kLoop, e.frame_id, kInvalidFrameId, title});
  }
  for (const MapMergeRecord& m : run.figures.merges) {
    markers.push_back({EventType::kMerge, m.frame_id, m.into_keyframe_id,
                       "merge: " + MergeText(m) + ", keyframe " + Int(m.frame_id) +
                           " recognized keyframe " + Int(m.into_keyframe_id) + " of map " +
                           Int(m.into_map_id) + ", " + Int(m.num_inliers) + " inliers"});
  }
  return markers;
}

// A diamond (loop) or a square (merge) of half-size r centred on (x, y).
void DrawMarker(const EventMarker& m, double x, double y, double r, Svg* svg) {
  const std::string d =
      m.type == EventType::kLoop
          ? "M" + Px(x) + " " + Px(y - r) + "L" + Px(x + r) + " " + Px(y) + "L" + Px(x) + " " +
                Px(y + r) + "L" + Px(x - r) + " " + Px(y) + "Z"
          : "M" + Px(x - r) + " " + Px(y - r) + "H" + Px(x + r) + "V" + Px(y + r) + "H" +
                Px(x - r) + "Z";
  svg->Path(d, EventColor(m.type), "#212121", std::string("mk mk-") + ToString(m.type),
            "stroke-width=\"1\" data-frame=\"" + Int(m.frame_id) + "\"", m.title);
}

// The markers at their frames' plot positions (`where`: nullopt for a frame
// not drawn); a merge also gets a dashed line to the keyframe it recognized.
void DrawTrajectoryMarkers(
    const ReportRun& run,
    const std::function<std::optional<std::pair<double, double>>(frame_t)>& where, Svg* svg) {
  for (const EventMarker& m : LoopAndMergeMarkers(run)) {
    const auto at = where(m.frame_id);
    if (!at) continue;
    if (const auto other = m.other_frame_id == kInvalidFrameId
                               ? std::nullopt
                               : where(m.other_frame_id)) {
      svg->Line(at->first, at->second, other->first, other->second, EventColor(m.type), 1.2,
                "mk-link", "stroke-dasharray=\"4,3\"");
    }
    DrawMarker(m, at->first, at->second, 5, svg);
  }
}

// The markers in the events lane (y to y + h); a merge also as a faint line
// down to `bottom` (the frames after it are in the other map).
void DrawTimelineMarkers(const ReportRun& run, const FrameAxis& axis, double y, double h,
                         double bottom, Svg* svg) {
  for (const EventMarker& m : LoopAndMergeMarkers(run)) {
    const double x = axis.X(m.frame_id) + axis.dx() / 2;
    if (m.type == EventType::kMerge) {
      svg->Line(x, y, x, bottom, EventColor(m.type), 0.8, "mkline",
                "stroke-opacity=\"0.5\" stroke-dasharray=\"3,3\"");
    }
    DrawMarker(m, x, y + h / 2, h / 2 - 1.5, svg);
  }
}

// The frame with id `id` (frames are by frame_id), or nullptr.
const ReportFrame* FindFrame(const ReportRun& run, frame_t id) {
  const auto it = std::lower_bound(
      run.frames.begin(), run.frames.end(), id,
      [](const ReportFrame& f, frame_t value) { return f.frame_id < value; });
  return it != run.frames.end() && it->frame_id == id ? &*it : nullptr;
}

// ---------------------------------------------------------------------------
// Sections.

constexpr double kTimelineWidth = 1160;
constexpr double kLabelWidth = 150;
constexpr double kRightMargin = 16;

std::string OverviewSvg(const std::vector<ReportRun>& runs) {
  std::vector<const ReportRun*> all;
  for (const ReportRun& r : runs) all.push_back(&r);
  const FrameAxis axis =
      MakeAxis(all, kLabelWidth, kTimelineWidth - kLabelWidth - kRightMargin);
  const double band = 26, gap = 8, top = 8;
  const double axis_y = top + static_cast<double>(runs.size()) * (band + gap);
  const double height = axis_y + 34;
  Svg svg(kTimelineWidth, height,
          "class=\"overview\" data-timeline=\"overview\" data-run=\"-1\" " +
              axis.DataAttributes());
  DrawFrameAxis(axis, top, axis_y, &svg);
  for (size_t k = 0; k < runs.size(); ++k) {
    const double y = top + static_cast<double>(k) * (band + gap);
    svg.Text(kLabelWidth - 8, y + band * 0.65, runs[k].label, "end", "lane");
    svg.Rect(axis.x0, y, axis.width, band, kNoMapColor, "bg");
    DrawStatusBand(runs[k], axis, y, band, runs[k].label, &svg);
  }
  svg.Line(axis.x0, top, axis.x0, axis_y, "#000", 1, "cursor",
           "visibility=\"hidden\" pointer-events=\"none\"");
  return svg.Finish();
}

// A trajectory plot; `second` is the row of PlotAxes for the vertical axis
// (1: top view, 2: side view).
std::string TrajectorySvg(const ReportRun& run, size_t run_index, const Eigen::Matrix3d& axes,
                          int second, const std::string& view) {
  const double width = 560, height = 430;
  const double left = 56, right = 12, top = 12, bottom = 44;
  const double pw = width - left - right, ph = height - top - bottom;
  const auto project = [&](const Eigen::Vector3d& p) {
    return std::make_pair(axes.row(0).dot(p), axes.row(second).dot(p));
  };
  std::vector<std::pair<double, double>> gt;
  for (const Eigen::Vector3d& p : run.ground_truth_positions) gt.push_back(project(p));
  double umin = 0, umax = 0, vmin = 0, vmax = 0;
  bool any = false;
  const auto extend = [&](const std::pair<double, double>& q) {
    if (!any) {
      umin = umax = q.first;
      vmin = vmax = q.second;
      any = true;
      return;
    }
    umin = std::min(umin, q.first);
    umax = std::max(umax, q.first);
    vmin = std::min(vmin, q.second);
    vmax = std::max(vmax, q.second);
  };
  for (const auto& q : gt) extend(q);
  for (const ReportFrame& f : run.frames) {
    if (f.position_source != PlotPosition::kNone) extend(project(f.position));
  }
  Svg svg(width, height,
          "class=\"traj\" data-traj=\"" + view + "\" data-run=\"" +
              Int(static_cast<int64_t>(run_index)) + "\"");
  svg.Rect(left, top, pw, ph, "#ffffff", "frame", "stroke=\"#bdbdbd\"");
  if (!any) {
    svg.Text(left + pw / 2, top + ph / 2, "no frame to draw", "middle", "note");
    return svg.Finish();
  }
  // Equal scale on both axes, 4% padding.
  const double du = std::max(umax - umin, 1e-9), dv = std::max(vmax - vmin, 1e-9);
  const double scale = std::min(pw / (du * 1.08), ph / (dv * 1.08));
  const double uc = (umin + umax) / 2, vc = (vmin + vmax) / 2;
  const auto sx = [&](double u) { return left + pw / 2 + (u - uc) * scale; };
  const auto sy = [&](double v) { return top + ph / 2 - (v - vc) * scale; };
  const auto to_px = [&](const std::pair<double, double>& q) {
    return std::make_pair(sx(q.first), sy(q.second));
  };
  // Grid and ticks (one step for both axes: equal scale).
  const double step = NiceStep(std::max(pw, ph) / scale, 8);
  for (double u = std::ceil((uc - pw / 2 / scale) / step) * step; sx(u) <= left + pw;
       u += step) {
    svg.Line(sx(u), top, sx(u), top + ph, "#eeeeee", 1, "grid");
    svg.Text(sx(u), top + ph + 14, TickLabel(u), "middle", "axis");
  }
  for (double v = std::ceil((vc - ph / 2 / scale) / step) * step; sy(v) >= top; v += step) {
    svg.Line(left, sy(v), left + pw, sy(v), "#eeeeee", 1, "grid");
    svg.Text(left - 4, sy(v) + 4, TickLabel(v), "end", "axis");
  }
  const std::string unit = run.has_ground_truth() ? " [m]" : " [map units]";
  svg.Text(left + pw, height - 6, "principal axis 1" + unit, "end", "axis");
  svg.Text(14, top + ph / 2, "principal axis " + Int(second + 1) + unit, "middle", "axis",
           "transform=\"rotate(-90 14 " + Px(top + ph / 2) + ")\"");

  // Ground truth, then the estimate per map (broken where frames are
  // missing), then the markers.
  std::vector<std::pair<double, double>> line;
  for (const auto& q : gt) line.push_back(to_px(q));
  svg.Polyline(line, kGroundTruthColor, 1.5, "gt");
  line.clear();
  const ReportFrame* previous = nullptr;
  for (const ReportFrame& f : run.frames) {
    const bool drawn = IsPosed(f.status) && f.position_source != PlotPosition::kGroundTruth &&
                       f.position_source != PlotPosition::kNone;
    if (!drawn) {
      previous = nullptr;
      continue;
    }
    if (previous == nullptr || previous->map_id != f.map_id ||
        previous->frame_id + 1 != f.frame_id) {
      svg.Polyline(line, "#757575", 0.8, "est");
      line.clear();
    }
    line.push_back(to_px(project(f.position)));
    previous = &f;
  }
  svg.Polyline(line, "#757575", 0.8, "est");
  for (FrameStatus status : kDrawOrder) {
    for (const ReportFrame& f : run.frames) {
      if (f.status != status || f.position_source == PlotPosition::kNone) continue;
      const auto [x, y] = to_px(project(f.position));
      const bool hollow = f.position_source == PlotPosition::kGroundTruth;
      const std::string cls = std::string("pt st-") + StatusName(status) + (hollow ? " gtpos" : "");
      const double r = IsPosed(status) ? 2.4 : 3.2;
      svg.Circle(x, y, r, hollow ? "none" : StatusColor(status),
                 hollow ? StatusColor(status) : "", cls, "data-f=\"" + Int(f.frame_id) + "\"");
    }
  }
  DrawTrajectoryMarkers(
      run,
      [&](frame_t id) -> std::optional<std::pair<double, double>> {
        const ReportFrame* f = FindFrame(run, id);
        if (f == nullptr || f->position_source == PlotPosition::kNone) return std::nullopt;
        return to_px(project(f->position));
      },
      &svg);
  return svg.Finish();
}

// Timeline of one run; lanes top to bottom.
std::string TimelineSvg(const ReportRun& run, size_t run_index) {
  const FrameAxis axis =
      MakeAxis({&run}, kLabelWidth, kTimelineWidth - kLabelWidth - kRightMargin);
  const double dx = axis.dx();
  const double bar = std::max(0.6, dx * 0.9);

  double y = 8;
  const double events_y = y, events_h = 14;
  y += events_h + 4;
  const double status_y = y, status_h = 22;
  y += status_h + 3;
  const double reason_y = y, reason_h = 12;
  y += reason_h + 3;
  const double map_y = y, map_h = 12;
  y += map_h + 3;
  const double kf_y = y, kf_h = 10;
  y += kf_h + 12;
  const double matched_y = y, matched_h = 80;
  y += matched_h + 14;
  const double points_y = y, points_h = 70;
  y += points_h + 14;
  const double time_y = y, time_h = 80;
  y += time_h;
  const double axis_y = y + 2;
  const double height = axis_y + 34;

  Svg svg(kTimelineWidth, height,
          "class=\"timeline\" data-timeline=\"run\" data-run=\"" +
              Int(static_cast<int64_t>(run_index)) + "\" " + axis.DataAttributes());
  DrawFrameAxis(axis, events_y, axis_y, &svg);
  const auto lane_label = [&](double ly, double lh, const std::string& text) {
    svg.Text(kLabelWidth - 8, ly + lh / 2 + 4, text, "end", "lane");
  };
  lane_label(events_y, events_h, "events");
  lane_label(status_y, status_h, "status");
  lane_label(reason_y, reason_h, "tracker's reason");
  lane_label(map_y, map_h, "map");
  lane_label(kf_y, kf_h, "keyframes");

  // Events: a tick in the events lane; tracking events also as a faint line
  // across every lane.
  for (const EventRecord& e : run.events) {
    if (e.frame_id == kInvalidFrameId) continue;
    const double x = axis.X(e.frame_id) + dx / 2;
    std::string title = std::string(ToString(e.type)) + " at frame " + Int(e.frame_id);
    if (e.map_id != kInvalidMapId) title += ", map " + Int(e.map_id);
    if (!e.detail.empty()) title += ": " + e.detail;
    if (IsTrackingEvent(e.type)) {
      svg.Line(x, events_y, x, axis_y, EventColor(e.type), 0.8, "evline",
               "stroke-opacity=\"0.35\" stroke-dasharray=\"3,3\"");
    }
    svg.Line(x, events_y, x, events_y + events_h, EventColor(e.type), 2.5,
             std::string("ev ev-") + ToString(e.type), "", title);
  }
  DrawTimelineMarkers(run, axis, events_y, events_h, axis_y, &svg);

  svg.Rect(axis.x0, status_y, axis.width, status_h, kNoMapColor, "bg");
  DrawStatusBand(run, axis, status_y, status_h, "", &svg);

  // Tracker's reason and map: runs of equal values.
  const auto runs_of = [&](const std::function<std::string(const ReportFrame&)>& key,
                           const std::function<void(const ReportFrame&, const ReportFrame&,
                                                    size_t)>& draw) {
    const std::vector<ReportFrame>& frames = run.frames;
    for (size_t i = 0; i < frames.size();) {
      size_t j = i + 1;
      const std::string k = key(frames[i]);
      while (j < frames.size() && key(frames[j]) == k &&
             frames[j].frame_id == frames[j - 1].frame_id + 1) {
        ++j;
      }
      draw(frames[i], frames[j - 1], j - i);
      i = j;
    }
  };
  const auto range_text = [](const ReportFrame& a, const ReportFrame& b) {
    return a.frame_id == b.frame_id ? "frame " + Int(a.frame_id)
                                    : "frames " + Int(a.frame_id) + "-" + Int(b.frame_id);
  };
  runs_of([](const ReportFrame& f) { return std::string(ToString(TrackerReason(f))); },
          [&](const ReportFrame& a, const ReportFrame& b, size_t n) {
            const FailureReason r = TrackerReason(a);
            if (r == FailureReason::kNone) return;
            svg.Rect(axis.X(a.frame_id), reason_y, dx * static_cast<double>(n), reason_h,
                     ReasonColor(r), std::string("rs rs-") + ToString(r), "",
                     range_text(a, b) + ": tracker: " + ToString(r));
          });
  std::map<map_t, size_t> map_index;
  for (const ReportMap& m : run.maps) map_index.emplace(m.map_id, map_index.size());
  runs_of([](const ReportFrame& f) { return Int(f.map_id); },
          [&](const ReportFrame& a, const ReportFrame& b, size_t n) {
            const double w = dx * static_cast<double>(n);
            if (a.map_id == kInvalidMapId) return;
            const auto it = map_index.find(a.map_id);
            const char* color = it == map_index.end()
                                    ? kNoMapColor
                                    : kMapPalette[it->second % std::size(kMapPalette)];
            svg.Rect(axis.X(a.frame_id), map_y, w, map_h, color, "map", "",
                     range_text(a, b) + ": map " + Int(a.map_id));
            if (w > 40) {
              svg.Text(axis.X(a.frame_id) + 3, map_y + map_h - 2, "map " + Int(a.map_id),
                       "start", "small");
            }
          });

  // Keyframes: a tick each, in the frame's status colour.
  for (const ReportFrame& f : run.frames) {
    if (!f.is_keyframe) continue;
    const double x = axis.X(f.frame_id) + dx / 2;
    svg.Line(x, kf_y, x, kf_y + kf_h, StatusColor(f.status), 1.2,
             std::string("kf st-") + StatusName(f.status), "",
             "keyframe " + Int(f.frame_id) + " (" + StatusName(f.status) + ")");
  }

  // A chart frame with its label and y range [0, ymax].
  const auto chart = [&](double cy, double ch, double ymax, const std::string& label,
                         const std::string& unit) {
    svg.Rect(axis.x0, cy, axis.width, ch, "#fafafa", "chart", "stroke=\"#e0e0e0\"");
    svg.Text(kLabelWidth - 8, cy + ch / 2 + 4, label, "end", "lane");
    svg.Text(axis.x0 - 3, cy + 9, TickLabel(ymax) + unit, "end", "small");
    svg.Text(axis.x0 - 3, cy + ch, "0", "end", "small");
  };

  // Matched map points: bars in the status colour.
  int max_matched = 0;
  for (const ReportFrame& f : run.frames) max_matched = std::max(max_matched, f.num_matched_points);
  const double matched_max = NiceCeil(max_matched);
  chart(matched_y, matched_h, matched_max, "matched map points", "");
  for (FrameStatus status : kStatuses) {
    std::vector<std::pair<double, std::pair<double, double>>> bars;
    for (const ReportFrame& f : run.frames) {
      if (f.status != status || f.num_matched_points <= 0) continue;
      const double top_y = matched_y + matched_h -
                           matched_h * f.num_matched_points / matched_max;
      bars.push_back({axis.X(f.frame_id) + dx / 2, {matched_y + matched_h, top_y}});
    }
    svg.Bars(bars, StatusColor(status), bar, std::string("matched st-") + StatusName(status));
  }

  // Map points created so far and kept at the end.
  int64_t max_points = 0;
  for (const ReportFrame& f : run.frames) max_points = std::max(max_points, f.points_created);
  const double points_max = NiceCeil(static_cast<double>(max_points));
  chart(points_y, points_h, points_max, "map points", "");
  for (int kept = 0; kept < 2; ++kept) {
    std::vector<std::pair<double, double>> line;
    for (const ReportFrame& f : run.frames) {
      const double v = static_cast<double>(kept ? f.points_kept : f.points_created);
      line.push_back({axis.X(f.frame_id) + dx / 2, points_y + points_h - points_h * v / points_max});
    }
    svg.Polyline(line, kept ? kPointsKeptColor : kPointsCreatedColor, kept ? 1.5 : 1.0,
                 kept ? "points-kept" : "points-created");
  }
  svg.Text(axis.x0 + 6, points_y + 12,
           "grey: created up to the frame; black: of those, kept to the end", "start", "small");

  // Track time (line) and recover time (bars); the range is capped at the
  // 98th percentile so that a few slow frames do not flatten the rest.
  std::vector<double> times;
  for (const ReportFrame& f : run.frames) {
    if (f.track_ms) times.push_back(*f.track_ms);
    if (f.recover_ms) times.push_back(*f.recover_ms);
  }
  double time_max = 1;
  bool clipped = false;
  if (!times.empty()) {
    std::vector<double> sorted = times;
    std::sort(sorted.begin(), sorted.end());
    const double p98 = sorted[std::min(sorted.size() - 1,
                                       static_cast<size_t>(0.98 * static_cast<double>(sorted.size())))];
    time_max = NiceCeil(p98 * 1.1);
    clipped = sorted.back() > time_max;
  }
  chart(time_y, time_h, time_max, "time per frame", " ms");
  const auto time_px = [&](double ms) {
    return time_y + time_h - time_h * std::min(ms, time_max) / time_max;
  };
  std::vector<std::pair<double, std::pair<double, double>>> recover_bars;
  for (const ReportFrame& f : run.frames) {
    if (f.recover_ms) {
      recover_bars.push_back({axis.X(f.frame_id) + dx / 2, {time_y + time_h, time_px(*f.recover_ms)}});
    }
  }
  svg.Bars(recover_bars, StatusColor(FrameStatus::kRecovered), bar, "recover-ms");
  std::vector<std::pair<double, double>> track_line;
  for (const ReportFrame& f : run.frames) {
    if (!f.track_ms) {
      svg.Polyline(track_line, kTrackTimeColor, 1, "track-ms");
      track_line.clear();
      continue;
    }
    track_line.push_back({axis.X(f.frame_id) + dx / 2, time_px(*f.track_ms)});
  }
  svg.Polyline(track_line, kTrackTimeColor, 1, "track-ms");
  svg.Text(axis.x0 + 6, time_y + 12,
           std::string("line: track time; blue bars: recover time") +
               (clipped ? "; values above " + TickLabel(time_max) + " ms drawn at the top" : ""),
           "start", "small");

  svg.Line(axis.x0, events_y, axis.x0, axis_y, "#000", 1, "cursor",
           "visibility=\"hidden\" pointer-events=\"none\"");
  return svg.Finish();
}

// ---------------------------------------------------------------------------
// Window scale over time.

// The bounds drawn around a consistent scale (1): kScaleBound and its inverse.
constexpr double kScaleBound = 1.5;
constexpr const char* kWindowColor = "#1e88e5";
constexpr const char* kWindowOutColor = "#d32f2f";
constexpr const char* kScaleBoundColor = "#ef6c00";

// A logarithmic vertical axis: [lo, hi] drawn from top + h (lo) up to top (hi).
struct LogAxis {
  double lo = 1 / kScaleBound;
  double hi = kScaleBound;
  double top = 0;
  double h = 1;

  double Y(double v) const {
    return top + h * (std::log(hi) - std::log(v)) / (std::log(hi) - std::log(lo));
  }
};

// Every relative window scale and both bounds, padded by 8% of the log range.
LogAxis WindowScaleAxis(const std::vector<ReportWindowScale>& windows, double top, double h) {
  LogAxis axis;
  for (const ReportWindowScale& w : windows) {
    if (!w.relative_scale) continue;
    axis.lo = std::min(axis.lo, *w.relative_scale);
    axis.hi = std::max(axis.hi, *w.relative_scale);
  }
  const double pad = 0.08 * std::log(axis.hi / axis.lo);
  axis.lo *= std::exp(-pad);
  axis.hi *= std::exp(pad);
  axis.top = top;
  axis.h = h;
  return axis;
}

// Grid lines at 1, 2 and 5 times the powers of ten in range (only the powers
// over more than 3 decades), then the dashed line at 1 and the bounds.
void DrawScaleGrid(const LogAxis& y, const FrameAxis& axis, Svg* svg) {
  const double x1 = axis.x0 + axis.width;
  const std::vector<double> labelled = {1.0, kScaleBound, 1 / kScaleBound};
  const bool dense = std::log10(y.hi / y.lo) <= 3;
  for (int e = static_cast<int>(std::floor(std::log10(y.lo)));
       e <= static_cast<int>(std::ceil(std::log10(y.hi))); ++e) {
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = m * std::pow(10.0, e);
      if ((m != 1 && !dense) || v < y.lo || v > y.hi || (e == 0 && m == 1)) continue;
      svg->Line(axis.x0, y.Y(v), x1, y.Y(v), "#eeeeee", 1, "grid");
      const bool clear = std::all_of(labelled.begin(), labelled.end(),
                                     [&](double l) { return std::abs(y.Y(v) - y.Y(l)) > 11; });
      if (clear) svg->Text(axis.x0 - 4, y.Y(v) + 4, TickLabel(v), "end", "axis");
    }
  }
  svg->Line(axis.x0, y.Y(1), x1, y.Y(1), "#212121", 1.2, "ws-one", "stroke-dasharray=\"6,4\"");
  svg->Text(axis.x0 - 4, y.Y(1) + 4, "1", "end", "axis");
  for (double b : {kScaleBound, 1 / kScaleBound}) {
    svg->Line(axis.x0, y.Y(b), x1, y.Y(b), kScaleBoundColor, 1, "ws-bound");
    svg->Text(axis.x0 - 4, y.Y(b) + 4, b > 1 ? "1.5" : "1/1.5", "end", "axis");
  }
}

// The plot of the windows' scales relative to the global one over the frame
// axis of the timeline: a segment per window (class "ws", "ws ws-out" outside
// the bounds) from its first to its last frame, with its figures as data-*.
std::string WindowScaleSvg(const ReportRun& run, size_t run_index) {
  const FrameAxis axis =
      MakeAxis({&run}, kLabelWidth, kTimelineWidth - kLabelWidth - kRightMargin);
  const double top = 10, h = 200, axis_y = top + h;
  const LogAxis y = WindowScaleAxis(run.window_scales, top, h);
  Svg svg(kTimelineWidth, axis_y + 34,
          "class=\"winscale\" data-run=\"" + Int(static_cast<int64_t>(run_index)) + "\" " +
              axis.DataAttributes() + " data-ylo=\"" + Exact(y.lo) + "\" data-yhi=\"" +
              Exact(y.hi) + "\"");
  svg.Rect(axis.x0, top, axis.width, h, "#fafafa", "chart", "stroke=\"#e0e0e0\"");
  DrawFrameAxis(axis, top, axis_y, &svg);
  DrawScaleGrid(y, axis, &svg);
  svg.Text(kLabelWidth - 8, top + h / 2 - 4, "window scale", "end", "lane");
  svg.Text(kLabelWidth - 8, top + h / 2 + 10, "/ global scale (log)", "end", "small");
  // The steps between consecutive windows (broken at degenerate ones) under
  // the segments.
  std::vector<std::pair<double, double>> steps;
  for (const ReportWindowScale& w : run.window_scales) {
    if (!w.relative_scale) {
      svg.Polyline(steps, "#90a4ae", 1, "ws-steps");
      steps.clear();
      continue;
    }
    steps.push_back({axis.X(w.first_frame), y.Y(*w.relative_scale)});
    steps.push_back({axis.X(w.last_frame) + axis.dx(), y.Y(*w.relative_scale)});
  }
  svg.Polyline(steps, "#90a4ae", 1, "ws-steps");
  const double t0 = run.frames.empty() ? 0 : run.frames.front().timestamp;
  for (size_t k = 0; k < run.window_scales.size(); ++k) {
    const ReportWindowScale& w = run.window_scales[k];
    if (!w.relative_scale) continue;
    const double rel = *w.relative_scale, py = y.Y(rel);
    const double x0 = axis.X(w.first_frame), x1 = axis.X(w.last_frame) + axis.dx();
    const bool out = rel > kScaleBound || rel < 1 / kScaleBound;
    const std::string title =
        "window " + Int(static_cast<int64_t>(k)) + ": frames " + Int(w.first_frame) + "-" +
        Int(w.last_frame) + " (" + Fixed(w.start_time - t0, 2) + "-" + Fixed(w.end_time - t0, 2) +
        " s), " + Int(static_cast<int64_t>(w.poses)) + " poses: scale " + Fixed(w.scale, 4) +
        ", " + Fixed(rel, 3) + " \u00d7 global";
    svg.Line(x0, py, x1, py, out ? kWindowOutColor : kWindowColor, 3, out ? "ws ws-out" : "ws",
             "data-first=\"" + Int(w.first_frame) + "\" data-last=\"" + Int(w.last_frame) +
                 "\" data-scale=\"" + Exact(w.scale) + "\" data-rel=\"" + Exact(rel) + "\"",
             title);
  }
  return svg.Finish();
}

// The window-scale plot of a run with ground truth, or one line when fewer
// than 2 windows have a scale.
std::string ScaleSection(const ReportRun& run, size_t run_index) {
  size_t scaled = 0;
  for (const ReportWindowScale& w : run.window_scales) scaled += w.relative_scale.has_value();
  const std::string window = Int(static_cast<int64_t>(run.options.window_poses));
  std::ostringstream s;
  if (scaled < 2) {
    s << "<p class=\"note ws-none\">Fewer than 2 windows of " << window
      << " matched poses with a scale (" << run.figures.matched << " poses matched, "
      << scaled << " window" << (scaled == 1 ? "" : "s")
      << " with a scale): no plot of the window scale over time.</p>\n";
    return s.str();
  }
  s << WindowScaleSvg(run, run_index);
  s << "<div class=\"legend\">" << Swatch(kWindowColor) << "window within the bounds "
    << Swatch(kWindowOutColor) << "outside them " << Swatch(kScaleBoundColor) << "1.5 and 1/1.5 "
    << Swatch("#212121") << "1 (dashed)</div>\n";
  s << "<p class=\"note\">Each segment is a window of " << window
    << " consecutive matched poses (timestamp order, across maps; a remainder of fewer than half "
       "a window joins the last), from its first to its last frame, at the scale of its own "
       "Sim(3) fit onto the ground truth over the scale of one "
    << (run.options.alignment == AlignmentType::kSim3 ? "Sim(3)" : "SE(3)")
    << " over every matched pose (global scale " << Fixed(run.figures.global_scale, 4)
    << "): 1 is a window that agrees with the whole run. Logarithmic axis; max / min "
    << Fixed(run.figures.window_scale_ratio, 2) << " over " << scaled << " windows";
  if (scaled < run.window_scales.size()) {
    s << "; " << run.window_scales.size() - scaled
      << " degenerate windows (camera still or on a line) have no scale and are not drawn";
  }
  s << ".</p>\n";
  return s.str();
}

// A row of the summary table.
struct SummaryRow {
  std::string label;
  const char* key;  // JSON key (data-key), empty for composite rows.
  std::function<std::string(const ReportFigures&)> text;
  std::function<std::optional<double>(const ReportFigures&)> exact;
};

// "12.5% (3 of 24)", or "n/a".
std::string ShareText(const std::optional<double>& share, size_t part, size_t whole) {
  if (!share) return "n/a";
  return Fixed(100 * *share, 1) + "% (" + Int(static_cast<int64_t>(part)) + " of " +
         Int(static_cast<int64_t>(whole)) + ")";
}

// The scale-consistency rows (slamdb_eval's figures); `options` of the
// evaluation for the stretch length in the labels.
std::vector<SummaryRow> ScaleRows(const TrajectoryEvalOptions& options) {
  const std::string stretch = TickLabel(options.stretch_seconds) + " s";
  return {
      {"window scale max / min", "window_scale_ratio",
       [](const ReportFigures& f) {
         if (!f.window_scale_ratio) return std::string("n/a");
         std::string text = Fixed(f.window_scale_ratio, 2);
         if (f.global_scale && *f.global_scale > 0) {
           text += " (windows " + Fixed(*f.window_scale_min / *f.global_scale, 3) + " to " +
                   Fixed(*f.window_scale_max / *f.global_scale, 3) + " \u00d7 global)";
         }
         return text;
       },
       [](const ReportFigures& f) { return f.window_scale_ratio; }},
      {"RMS displacement error over " + stretch + " [m]", "displacement_rmse_m",
       [](const ReportFigures& f) { return Fixed(f.displacement_rmse_m, 4); },
       [](const ReportFigures& f) { return f.displacement_rmse_m; }},
      {TickLabel(options.stretch_seconds) + "-s stretches under half the true displacement", "short_stretch_share",
       [](const ReportFigures& f) {
         return ShareText(f.short_stretch_share, f.short_stretches, f.counted_stretches);
       },
       [](const ReportFigures& f) { return f.short_stretch_share; }},
  };
}

// `rows` with the scale rows after "matched" when a run has ground truth.
std::vector<SummaryRow> WithScaleRows(std::vector<SummaryRow> rows,
                                      const std::vector<ReportRun>& runs) {
  const auto with_gt = std::find_if(runs.begin(), runs.end(),
                                    [](const ReportRun& r) { return r.has_ground_truth(); });
  if (with_gt == runs.end()) return rows;
  const auto after = std::find_if(rows.begin(), rows.end(), [](const SummaryRow& row) {
    return std::strcmp(row.key, "matched") == 0;
  });
  const std::vector<SummaryRow> scale = ScaleRows(with_gt->options);
  rows.insert(after == rows.end() ? after : after + 1, scale.begin(), scale.end());
  return rows;
}

// The summary table: one row per figure, one column per run. The
// scale-consistency rows only when a run has ground truth.
std::string SummaryTable(const std::vector<ReportRun>& runs) {
  using Row = SummaryRow;
  const auto none = [](const ReportFigures&) -> std::optional<double> { return std::nullopt; };
  const std::vector<Row> rows = {
      {"frames", "frames", [](const ReportFigures& f) { return Int(f.frames); },
       [](const ReportFigures& f) { return std::optional<double>(f.frames); }},
      {"tracked / recovered / lost", "",
       [](const ReportFigures& f) {
         return Int(f.tracked) + " / " + Int(f.recovered) + " / " + Int(f.untracked) +
                (f.unrecoverable > 0 ? " (" + Int(f.unrecoverable) + " unrecoverable)" : "");
       },
       none},
      {"online TCR", "online_tcr", [](const ReportFigures& f) { return Fixed(f.online_tcr, 4); },
       [](const ReportFigures& f) { return f.online_tcr; }},
      {"overall TCR", "overall_tcr",
       [](const ReportFigures& f) { return Fixed(f.overall_tcr, 4); },
       [](const ReportFigures& f) { return f.overall_tcr; }},
      {"RMS ATE [m]", "ate_rmse_m", [](const ReportFigures& f) { return Fixed(f.ate_rmse_m, 4); },
       [](const ReportFigures& f) { return f.ate_rmse_m; }},
      {"RMS ATE tracked / recovered [m]", "",
       [](const ReportFigures& f) {
         return Fixed(f.ate_tracked_rmse_m, 4) + " / " + Fixed(f.ate_recovered_rmse_m, 4);
       },
       none},
      {"RMS RPE [m]", "rpe_trans_rmse_m",
       [](const ReportFigures& f) { return Fixed(f.rpe_trans_rmse_m, 4); },
       [](const ReportFigures& f) { return f.rpe_trans_rmse_m; }},
      {"RMS RPE rotation [deg]", "rpe_rot_rmse_deg",
       [](const ReportFigures& f) { return Fixed(f.rpe_rot_rmse_deg, 3); },
       [](const ReportFigures& f) { return f.rpe_rot_rmse_deg; }},
      {"poses matched to GT", "matched",
       [](const ReportFigures& f) { return Int(static_cast<int64_t>(f.matched)); },
       [](const ReportFigures& f) { return std::optional<double>(f.matched); }},
      {"maps", "maps", [](const ReportFigures& f) { return Int(f.maps); },
       [](const ReportFigures& f) { return std::optional<double>(f.maps); }},
      {"maps at the end", "maps_at_end", [](const ReportFigures& f) { return Int(f.maps_at_end); },
       [](const ReportFigures& f) { return std::optional<double>(f.maps_at_end); }},
      {"merges", "merges",
       [](const ReportFigures& f) {
         std::string text;
         for (const MapMergeRecord& m : f.merges) text += (text.empty() ? "" : "; ") + MergeText(m);
         return text.empty() ? std::string("none") : text;
       },
       [](const ReportFigures& f) { return std::optional<double>(f.merges.size()); }},
      {"keyframes", "keyframes", [](const ReportFigures& f) { return Int(f.keyframes); },
       [](const ReportFigures& f) { return std::optional<double>(f.keyframes); }},
      {"map points", "map_points", [](const ReportFigures& f) { return Int(f.map_points); },
       [](const ReportFigures& f) { return std::optional<double>(f.map_points); }},
      {"mean track time [ms]", "mean_track_ms",
       [](const ReportFigures& f) { return Fixed(f.mean_track_ms, 2); },
       [](const ReportFigures& f) { return f.mean_track_ms; }},
      {"mean recover time [ms]", "mean_recover_ms",
       [](const ReportFigures& f) {
         return f.mean_recover_ms
                    ? Fixed(f.mean_recover_ms, 2) + " (" + Int(f.recover_frames) + " frames)"
                    : std::string("n/a");
       },
       [](const ReportFigures& f) { return f.mean_recover_ms; }},
  };
  const std::vector<Row> table = WithScaleRows(rows, runs);
  std::ostringstream s;
  s << "<table class=\"summary\" id=\"summary-table\">\n<thead><tr><th></th>";
  for (const ReportRun& r : runs) s << "<th>" << HtmlEscape(r.label) << "</th>";
  s << "</tr></thead>\n<tbody>\n";
  for (const Row& row : table) {
    s << "<tr><th>" << HtmlEscape(row.label) << "</th>";
    for (const ReportRun& r : runs) {
      s << "<td";
      if (row.key[0] != '\0') {
        s << " data-key=\"" << row.key << "\" data-value=\"" << Exact(row.exact(r.figures))
          << '"';
      }
      s << '>' << HtmlEscape(row.text(r.figures)) << "</td>";
    }
    s << "</tr>\n";
  }
  s << "</tbody></table>\n";
  return s.str();
}

std::string RunInputs(const ReportRun& run) {
  std::ostringstream s;
  s << "<p class=\"inputs\">database <code>" << HtmlEscape(run.db_path) << "</code>";
  if (run.run && !run.run->dataset_path.empty()) {
    s << ", dataset <code>" << HtmlEscape(run.run->dataset_path) << "</code>";
  }
  s << ", ground truth ";
  if (run.has_ground_truth()) {
    s << "<code>" << HtmlEscape(run.ground_truth_path) << "</code> ("
      << (run.options.alignment == AlignmentType::kSim3 ? "Sim(3)" : "SE(3)")
      << " alignment per map, association max difference "
      << TickLabel(run.options.max_time_difference) << " s, RPE delta "
      << TickLabel(run.options.rpe_delta) << " s)";
  } else {
    s << "none";
  }
  if (run.run) {
    s << "<br>run of " << HtmlEscape(run.run->started_at) << " by slamdb "
      << HtmlEscape(run.run->program_version);
    if (!run.run->command_line.empty()) {
      s << ": <code>" << HtmlEscape(run.run->command_line) << "</code>";
    }
    if (run.run->finished_at.empty()) {
      s << "<br><b>The run did not finish</b> (no finished_at: still running, stopped or "
           "crashed); the report shows the frames written so far.";
    } else {
      s << ", finished " << HtmlEscape(run.run->finished_at);
    }
  }
  s << "</p>\n";
  return s.str();
}

// The principal axes of the trajectory plots and the 3-D view: of the ground
// truth, or of the drawn frames without it.
Eigen::Matrix3d RunPlotAxes(const ReportRun& run) {
  std::vector<Eigen::Vector3d> basis = run.ground_truth_positions;
  if (basis.empty()) {
    for (const ReportFrame& f : run.frames) {
      if (f.position_source != PlotPosition::kNone) basis.push_back(f.position);
    }
  }
  return PlotAxes(basis);
}

std::string TrajectorySection(const ReportRun& run, size_t run_index) {
  const Eigen::Matrix3d axes = RunPlotAxes(run);
  // Merged maps hold no frames: they are not counted.
  size_t aligned = 0, maps = 0;
  for (const ReportMap& m : run.maps) {
    aligned += m.aligned;
    maps += m.merged_into == kInvalidMapId;
  }
  std::ostringstream s;
  s << "<div class=\"plots\">\n<figure>" << TrajectorySvg(run, run_index, axes, 1, "top")
    << "<figcaption>Top view (principal axes 1 and 2)</figcaption></figure>\n<figure>"
    << TrajectorySvg(run, run_index, axes, 2, "side")
    << "<figcaption>Side view (principal axes 1 and 3)</figcaption></figure>\n</div>\n";
  s << "<div class=\"legend\">" << MarkerLegend() << "</div>\n";
  s << "<p class=\"note\">";
  if (run.has_ground_truth()) {
    s << "Grey line: ground truth. Filled markers: the estimate of each posed frame after its "
         "map's alignment onto the ground truth (slamdb_eval's, "
      << aligned << " of " << maps << " maps aligned"
      << (maps < run.maps.size() ? ", merged maps not counted" : "")
      << "). Hollow markers: frames without an aligned pose (lost, unrecoverable, or in a map "
         "that could not be aligned), at their ground-truth position.";
  } else {
    s << "No ground truth: each map is drawn in its own coordinates (not aligned); frames "
         "without a pose are shown on the timeline only.";
  }
  s << " Axes: the principal directions of the "
    << (run.has_ground_truth() ? "ground truth" : "estimate") << ".</p>\n";
  return s.str();
}

// The 3-D view of a run: a canvas the inline viewer (kViewerScript) draws
// from the run's "view3d" data, its status line and what it shows.
std::string View3dSection(const ReportRun& run, size_t run_index) {
  const ReportPointCloud& c = run.cloud;
  size_t cameras = 0, at_ground_truth = 0;
  for (const ReportFrame& f : run.frames) {
    cameras += f.position_source != PlotPosition::kNone;
    at_ground_truth += f.position_source == PlotPosition::kGroundTruth;
  }
  const std::string k = Int(static_cast<int64_t>(run_index));
  std::ostringstream s;
  s << "<div class=\"view3d\" id=\"view3d-" << k << "\">\n<canvas class=\"view3d\" data-run=\"" << k
    << "\" width=\"" << Int(static_cast<int64_t>(kTimelineWidth)) << "\" height=\"560\"></canvas>\n"
    << "<div class=\"view3d-status\" data-run=\"" << k
    << "\">The 3-D view needs JavaScript.</div>\n</div>\n";
  s << "<div class=\"legend\"><b>cameras</b> ";
  for (FrameStatus st : kStatuses) s << Swatch(StatusColor(st)) << StatusName(st) << " ";
  s << "(dashed: drawn at the frame's ground-truth pose) <b>map points</b> "
    << Swatch(kViewPointColor)
    << (run.has_ground_truth() ? " <b>ground truth</b> " + Swatch(kGroundTruthColor) : "")
    << "</div>\n";
  s << "<p class=\"note view3d-note\" data-points-shown=\"" << c.positions.size()
    << "\" data-points-drawable=\"" << c.drawable << "\" data-points=\"" << c.points
    << "\" data-cameras=\"" << cameras << "\">Drag to rotate, shift-drag to pan, wheel to zoom, "
       "double-click to reset. Map points: "
    << c.positions.size() << " shown of " << c.points << " not culled";
  if (run.has_ground_truth() && c.drawable < c.points) {
    s << " (" << c.points - c.drawable
      << " in maps not aligned onto the ground truth are left out)";
  }
  if (static_cast<int64_t>(c.positions.size()) < c.drawable) {
    s << ", an even subsample of " << c.drawable;
  }
  s << ". Cameras: " << cameras << " of " << run.frames.size() << " frames";
  if (run.has_ground_truth()) {
    s << ", " << at_ground_truth
      << " of them at their ground-truth pose (no aligned pose); the rest and the points after "
         "their map's alignment, as in the trajectory plots";
  } else {
    s << " (frames without a pose are not drawn); no ground truth: each map in its own "
         "coordinates";
  }
  s << ". Up: principal axis 3 of the trajectory plots.</p>\n";
  return s.str();
}

std::string StretchTable(const ReportRun& run) {
  std::ostringstream s;
  if (run.loss_stretches.empty()) {
    return "<p>The tracker tracked every frame.</p>\n";
  }
  s << "<table class=\"list stretches\">\n<thead><tr><th>first</th><th>last</th><th>frames</th>"
       "<th>recovered</th><th>unrecoverable</th><th>still lost</th><th>tracker's reasons</th>"
       "<th>ended by</th></tr></thead>\n<tbody>\n";
  for (const LossStretch& l : run.loss_stretches) {
    std::string reasons;
    for (FailureReason r : l.tracker_reasons) {
      reasons += (reasons.empty() ? "" : ", ") + Swatch(ReasonColor(r)) + ToString(r);
    }
    s << "<tr><td>" << l.first << "</td><td>" << l.last << "</td><td>" << l.frames
      << "</td><td>" << l.recovered << "</td><td>" << l.unrecoverable << "</td><td>" << l.lost
      << "</td><td>" << reasons << "</td><td>" << HtmlEscape(l.ended_by) << "</td></tr>\n";
  }
  s << "</tbody></table>\n";
  return s.str();
}

std::string MapTable(const ReportRun& run) {
  std::ostringstream s;
  if (run.maps.empty()) return "<p>No map was made.</p>\n";
  s << "<table class=\"list maps\">\n<thead><tr><th>map</th><th>created at frame</th>"
       "<th>reason</th><th>posed frames</th><th>keyframes</th><th>map points</th>"
       "<th>aligned</th><th>scale</th><th>RMS ATE [m]</th><th>merged into</th></tr></thead>\n"
       "<tbody>\n";
  std::map<map_t, size_t> index;
  for (const ReportMap& m : run.maps) {
    const size_t k = index.size();
    index[m.map_id] = k;
    s << "<tr><td>" << Swatch(kMapPalette[k % std::size(kMapPalette)]) << m.map_id
      << "</td><td>" << m.created_frame_id << "</td><td>" << ToString(m.reason) << "</td><td>"
      << m.posed_frames << "</td><td>" << m.keyframes << "</td><td>" << m.points << "</td><td>"
      << (!run.has_ground_truth() || m.merged_into != kInvalidMapId ? "n/a"
          : m.aligned                                             ? "yes"
                                                                  : "no")
      << "</td><td>"
      << Fixed(m.scale, 4) << "</td><td>" << Fixed(m.ate_rmse_m, 4) << "</td><td>"
      << (m.merged_into == kInvalidMapId
              ? std::string()
              : "map " + Int(m.merged_into) + " at frame " + Int(m.merged_at_frame))
      << "</td></tr>\n";
  }
  s << "</tbody></table>\n";
  return s.str();
}

std::string EventTable(const ReportRun& run) {
  if (run.events.empty()) return "<p>No events.</p>\n";
  std::ostringstream s;
  s << "<table class=\"list events\">\n<thead><tr><th>#</th><th>frame</th><th>event</th>"
       "<th>map</th><th>detail</th></tr></thead>\n<tbody>\n";
  for (size_t i = 0; i < run.events.size(); ++i) {
    const EventRecord& e = run.events[i];
    s << "<tr class=\"event ev-" << ToString(e.type) << "\"><td>" << i + 1 << "</td><td>"
      << (e.frame_id == kInvalidFrameId ? std::string() : Int(e.frame_id)) << "</td><td>"
      << Swatch(EventColor(e.type)) << ToString(e.type) << "</td><td>"
      << (e.map_id == kInvalidMapId ? std::string() : Int(e.map_id)) << "</td><td>"
      << HtmlEscape(e.detail) << "</td></tr>\n";
  }
  s << "</tbody></table>\n";
  return s.str();
}

// A run's "window_scales" (empty without ground truth).
void WriteWindowScales(const ReportRun& r, JsonWriter* json) {
  JsonWriter& w = *json;
  w.Key("window_scales").BeginArray();
  for (const ReportWindowScale& ws : r.window_scales) {
    w.BeginObject()
        .Field("first_frame", ws.first_frame)
        .Field("last_frame", ws.last_frame)
        .Field("first_time_s", ws.start_time)
        .Field("last_time_s", ws.end_time)
        .Field("poses", ws.poses)
        .Field("scale", ws.scale)
        .Field("relative_scale", ws.relative_scale)
        .EndObject();
  }
  w.EndArray();
}

// The embedded data: figures (slamdb_eval's keys) and per-frame columns.
std::string DataJson(const std::vector<ReportRun>& runs) {
  JsonWriter w(0);
  w.BeginObject();
  w.Key("runs").BeginArray();
  for (const ReportRun& r : runs) {
    const ReportFigures& f = r.figures;
    w.BeginObject();
    w.Field("label", r.label);
    w.Field("db", r.db_path);
    w.Field("ground_truth", r.has_ground_truth() ? std::optional<std::string>(r.ground_truth_path)
                                                 : std::nullopt);
    w.Key("figures").BeginObject();
    w.Field("frames", f.frames);
    w.Field("tracked", f.tracked);
    w.Field("recovered", f.recovered);
    w.Field("untracked", f.untracked);
    w.Field("unrecoverable", f.unrecoverable);
    w.Field("online_tcr", f.online_tcr);
    w.Field("overall_tcr", f.overall_tcr);
    w.Field("matched", f.matched);
    w.Field("ate_rmse_m", f.ate_rmse_m);
    w.Field("ate_tracked_rmse_m", f.ate_tracked_rmse_m);
    w.Field("ate_recovered_rmse_m", f.ate_recovered_rmse_m);
    w.Field("rpe_trans_rmse_m", f.rpe_trans_rmse_m);
    w.Field("rpe_rot_rmse_deg", f.rpe_rot_rmse_deg);
    w.Field("scale", f.scale);
    w.Field("global_scale", f.global_scale);
    w.Field("window_scale_min", f.window_scale_min);
    w.Field("window_scale_max", f.window_scale_max);
    w.Field("window_scale_ratio", f.window_scale_ratio);
    w.Field("stretches", f.stretches);
    w.Field("displacement_rmse_m", f.displacement_rmse_m);
    w.Field("short_stretch_share", f.short_stretch_share);
    w.Field("maps", f.maps);
    w.Field("keyframes", f.keyframes);
    w.Field("map_points", f.map_points);
    w.Field("mean_track_ms", f.mean_track_ms);
    w.Field("mean_recover_ms", f.mean_recover_ms);
    w.Field("recover_frames", f.recover_frames);
    w.Field("maps_at_end", f.maps_at_end);
    w.Field("merges", f.merges.size());
    w.EndObject();
    w.Key("merges").BeginArray();
    for (const MapMergeRecord& m : f.merges) {
      w.BeginObject();
      w.Field("from_map_id", m.from_map_id);
      w.Field("into_map_id", m.into_map_id);
      w.Field("frame_id", m.frame_id);
      w.Field("into_keyframe_id", m.into_keyframe_id);
      w.Field("scale", m.into_from_from.scale);
      w.Field("num_inliers", m.num_inliers);
      w.EndObject();
    }
    w.EndArray();
    WriteWindowScales(r, &w);
    w.Key("frames").BeginObject();
    const auto column = [&](const char* key, const std::function<void(const ReportFrame&)>& v) {
      w.Key(key).BeginArray();
      for (const ReportFrame& fr : r.frames) v(fr);
      w.EndArray();
    };
    column("frame_id", [&](const ReportFrame& fr) { w.Value(fr.frame_id); });
    column("status", [&](const ReportFrame& fr) { w.Value(StatusName(fr.status)); });
    column("tracker_reason", [&](const ReportFrame& fr) {
      const FailureReason t = TrackerReason(fr);
      if (t == FailureReason::kNone) {
        w.Null();
      } else {
        w.Value(ToString(t));
      }
    });
    column("reason", [&](const ReportFrame& fr) {
      if (fr.reason == FailureReason::kNone) {
        w.Null();
      } else {
        w.Value(ToString(fr.reason));
      }
    });
    column("map_id", [&](const ReportFrame& fr) { w.Value(fr.map_id); });
    column("keyframe", [&](const ReportFrame& fr) { w.Value(fr.is_keyframe); });
    column("matched", [&](const ReportFrame& fr) { w.Value(fr.num_matched_points); });
    column("map_points", [&](const ReportFrame& fr) { w.Value(fr.points_kept); });
    column("track_ms", [&](const ReportFrame& fr) { w.Value(fr.track_ms); });
    column("recover_ms", [&](const ReportFrame& fr) { w.Value(fr.recover_ms); });
    column("ate_m", [&](const ReportFrame& fr) { w.Value(fr.ate_error); });
    column("position", [&](const ReportFrame& fr) { w.Value(ToString(fr.position_source)); });
    w.EndObject();
    // The 3-D view: float32 arrays in base64. cameras: per frame x y z of
    // its position and w x y z of its rotation (NaN when not drawn).
    w.Key("view3d").BeginObject();
    w.Field("points_total", r.cloud.points);
    w.Field("points_drawable", r.cloud.drawable);
    w.Field("points_shown", r.cloud.positions.size());
    const Eigen::Matrix3d axes = RunPlotAxes(r);
    w.Key("axes").BeginArray();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) w.Value(axes(i, j));
    }
    w.EndArray();
    std::vector<float> values;
    for (const Eigen::Vector3d& p : r.cloud.positions) {
      for (int i = 0; i < 3; ++i) values.push_back(static_cast<float>(p[i]));
    }
    w.Field("points", Float32Base64(values));
    values.clear();
    for (const ReportFrame& fr : r.frames) {
      if (fr.position_source == PlotPosition::kNone) {
        values.insert(values.end(), 7, std::numeric_limits<float>::quiet_NaN());
        continue;
      }
      const Eigen::Quaterniond& q = fr.rotation;
      for (double v : {fr.position.x(), fr.position.y(), fr.position.z(), q.w(), q.x(), q.y(),
                       q.z()}) {
        values.push_back(static_cast<float>(v));
      }
    }
    w.Field("cameras", Float32Base64(values));
    values.clear();
    for (const Eigen::Vector3d& p : r.ground_truth_positions) {
      for (int i = 0; i < 3; ++i) values.push_back(static_cast<float>(p[i]));
    }
    w.Field("ground_truth", Float32Base64(values));
    w.EndObject();
    w.EndObject();
  }
  w.EndArray();
  w.Key("colors").BeginObject();
  for (FrameStatus st : kStatuses) w.Field(StatusName(st), StatusColor(st));
  w.Field("points", kViewPointColor);
  w.Field("ground_truth", kGroundTruthColor);
  w.EndObject();
  w.EndObject();
  // No '<' inside the script element ("</script" would end it): the JSON
  // escape \u003c reads back as the same text.
  const std::string json = w.str();
  std::string out;
  out.reserve(json.size());
  for (char c : json) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

constexpr char kStyle[] = R"css(
body { font-family: sans-serif; font-size: 14px; color: #212121; margin: 16px 24px; }
h1 { font-size: 22px; margin: 0 0 8px; }
h2 { font-size: 18px; margin: 28px 0 8px; border-bottom: 1px solid #e0e0e0; }
h3 { font-size: 15px; margin: 18px 0 6px; }
code { font-size: 12px; }
table { border-collapse: collapse; margin: 6px 0; }
th, td { border: 1px solid #e0e0e0; padding: 3px 8px; text-align: right; }
th { background: #f5f5f5; }
table.summary tbody th, table.list td:last-child { text-align: left; }
.sw { display: inline-block; width: 10px; height: 10px; margin: 0 3px 0 6px; border: 1px solid #9e9e9e; vertical-align: middle; }
.legend { font-size: 12px; margin: 4px 0 8px; line-height: 20px; }
.mksw { display: inline-block; width: 8px; height: 8px; margin: 0 5px 0 8px; border: 1px solid #212121; vertical-align: middle; }
.mksw-loop { transform: rotate(45deg); }
.note { font-size: 12px; color: #616161; max-width: 1160px; }
.plots { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; }
figcaption { font-size: 12px; color: #616161; text-align: center; }
svg text { font-family: sans-serif; font-size: 11px; fill: #424242; }
svg text.small { font-size: 10px; }
svg text.lane { font-size: 12px; fill: #212121; }
canvas.view3d { display: block; border: 1px solid #bdbdbd; cursor: grab; max-width: 100%; }
.view3d-status { font-size: 12px; color: #424242; margin: 2px 0; }
#tip { position: absolute; display: none; white-space: pre; background: #ffffe0; border: 1px solid #9e9e9e; padding: 4px 6px; font-size: 12px; pointer-events: none; }
)css";

// Tooltips: the frame under the mouse on the timelines (all runs on the
// overview) and the frame of a trajectory marker.
constexpr char kScript[] = R"js(
(function () {
  'use strict';
  var source = document.getElementById('slamdb-report-data');
  var tip = document.getElementById('tip');
  if (!source || !tip) return;
  var data = JSON.parse(source.textContent);
  var index = data.runs.map(function (run) {
    var m = {};
    run.frames.frame_id.forEach(function (id, i) { m[id] = i; });
    return m;
  });
  function fmt(v, d) { return v === null || v === undefined ? 'n/a' : v.toFixed(d); }
  function describe(k, id, full) {
    var f = data.runs[k].frames, i = index[k][id];
    var s = data.runs.length > 1 ? data.runs[k].label + ': ' : '';
    if (i === undefined) return s + 'no frame ' + id;
    s += 'frame ' + id + ': ' + f.status[i];
    if (f.tracker_reason[i] !== null) s += ' (tracker: ' + f.tracker_reason[i] + ')';
    if (f.reason[i] !== null && f.reason[i] !== f.tracker_reason[i]) s += ', ' + f.reason[i];
    if (!full) return s;
    s += '\nmap ' + (f.map_id[i] < 0 ? 'none' : f.map_id[i]) + (f.keyframe[i] ? ', keyframe' : '');
    s += '\nmatched map points ' + f.matched[i] + ', map points ' + f.map_points[i];
    s += '\ntrack ' + fmt(f.track_ms[i], 2) + ' ms, recover ' + fmt(f.recover_ms[i], 2) + ' ms';
    if (f.ate_m[i] !== null) s += '\nATE ' + fmt(f.ate_m[i], 4) + ' m';
    return s;
  }
  function show(e, text) {
    tip.textContent = text;
    tip.style.display = 'block';
    tip.style.left = (e.pageX + 14) + 'px';
    tip.style.top = (e.pageY + 14) + 'px';
  }
  function hide() { tip.style.display = 'none'; }
  Array.prototype.forEach.call(document.querySelectorAll('svg[data-timeline]'), function (svg) {
    var k = Number(svg.getAttribute('data-run'));
    var x0 = Number(svg.getAttribute('data-x0')), dx = Number(svg.getAttribute('data-dx'));
    var first = Infinity;
    data.runs.forEach(function (run, j) {
      if ((k < 0 || j === k) && run.frames.frame_id.length > 0) first = Math.min(first, run.frames.frame_id[0]);
    });
    var cursor = svg.querySelector('.cursor');
    svg.addEventListener('mousemove', function (e) {
      var ctm = svg.getScreenCTM();
      if (!ctm || !isFinite(first)) return;
      var p = svg.createSVGPoint();
      p.x = e.clientX; p.y = e.clientY;
      p = p.matrixTransform(ctm.inverse());
      var id = first + Math.floor((p.x - x0) / dx);
      if (p.x < x0) { hide(); return; }
      var lines = [];
      data.runs.forEach(function (run, j) { if (k < 0 || j === k) lines.push(describe(j, id, k >= 0)); });
      show(e, lines.join('\n'));
      if (cursor) {
        var x = x0 + (id - first + 0.5) * dx;
        cursor.setAttribute('x1', x); cursor.setAttribute('x2', x);
        cursor.setAttribute('visibility', 'visible');
      }
    });
    svg.addEventListener('mouseleave', function () {
      hide();
      if (cursor) cursor.setAttribute('visibility', 'hidden');
    });
  });
  Array.prototype.forEach.call(document.querySelectorAll('svg[data-traj]'), function (svg) {
    var k = Number(svg.getAttribute('data-run'));
    svg.addEventListener('mouseover', function (e) {
      var f = e.target.getAttribute && e.target.getAttribute('data-f');
      if (f === null || f === undefined) return;
      show(e, describe(k, Number(f), true));
    });
    svg.addEventListener('mouseout', hide);
  });
})();
)js";

// The 3-D view (canvas 2-D, own perspective projection): orbit by drag, pan
// by shift-drag, zoom by wheel, reset by double-click. Each canvas records
// what it drew in data-drawn-points / data-drawn-cameras and its view in
// data-view (for tests and the curious).
constexpr char kViewerScript[] = R"js(
(function () {
  'use strict';
  var source = document.getElementById('slamdb-report-data');
  if (!source) return;
  var data = JSON.parse(source.textContent);
  var kFov = 50 * Math.PI / 180;
  var kDrawOrder = ['tracked', 'recovered', 'unrecoverable', 'lost'];
  function floats(b64) {
    var s = atob(b64), n = s.length >> 2, bytes = new DataView(new ArrayBuffer(s.length));
    for (var i = 0; i < s.length; ++i) bytes.setUint8(i, s.charCodeAt(i));
    var out = new Float32Array(n);
    for (var j = 0; j < n; ++j) out[j] = bytes.getFloat32(4 * j, true);
    return out;
  }
  // Row-major 3x3 times (x, y, z).
  function mul(m, x, y, z) {
    return [m[0] * x + m[1] * y + m[2] * z, m[3] * x + m[4] * y + m[5] * z,
            m[6] * x + m[7] * y + m[8] * z];
  }
  function quantile(sorted, q) {
    return sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
  }
  Array.prototype.forEach.call(document.querySelectorAll('canvas.view3d'), function (canvas) {
    var k = Number(canvas.getAttribute('data-run'));
    var run = data.runs[k], view = run.view3d;
    var status = document.querySelector('.view3d-status[data-run="' + k + '"]');
    var ctx = canvas.getContext('2d');
    if (!ctx) { if (status) status.textContent = 'This browser has no canvas 2-D.'; return; }
    var axes = view.axes;
    // Everything in the plots' principal axes: x, y the top view, z up.
    function toAxes(a) {
      var out = new Float32Array(a.length);
      for (var i = 0; i + 2 < a.length; i += 3) {
        var p = mul(axes, a[i], a[i + 1], a[i + 2]);
        out[i] = p[0]; out[i + 1] = p[1]; out[i + 2] = p[2];
      }
      return out;
    }
    var points = toAxes(floats(view.points));
    var gt = toAxes(floats(view.ground_truth));
    var raw = floats(view.cameras), cams = [];
    var statuses = run.frames.status, where = run.frames.position;
    for (var i = 0; i < statuses.length; ++i) {
      var o = 7 * i;
      if (!isFinite(raw[o])) continue;
      var w = raw[o + 3], x = raw[o + 4], y = raw[o + 5], z = raw[o + 6];
      // world_from_cam rotation, then into the axes.
      var r = [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
               2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
               2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)];
      var m = [];
      for (var a = 0; a < 3; ++a) {
        for (var b = 0; b < 3; ++b) {
          m.push(axes[3 * a] * r[b] + axes[3 * a + 1] * r[3 + b] + axes[3 * a + 2] * r[6 + b]);
        }
      }
      cams.push({c: mul(axes, raw[o], raw[o + 1], raw[o + 2]), r: m, status: statuses[i],
                 gt: where[i] === 'ground_truth'});
    }
    // The initial view fits the cameras, the ground truth and the points
    // between their 10% and 90% quantiles per axis (monocular maps have far
    // points; the wheel zooms out to them).
    var lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    function grow(p) {
      for (var a = 0; a < 3; ++a) { lo[a] = Math.min(lo[a], p[a]); hi[a] = Math.max(hi[a], p[a]); }
    }
    cams.forEach(function (c) { grow(c.c); });
    for (var g = 0; g + 2 < gt.length; g += 3) grow([gt[g], gt[g + 1], gt[g + 2]]);
    if (points.length >= 3) {
      var q = [[], [], []];
      for (var p = 0; p + 2 < points.length; p += 3) {
        for (var a2 = 0; a2 < 3; ++a2) q[a2].push(points[p + a2]);
      }
      q.forEach(function (v) { v.sort(function (u, t) { return u - t; }); });
      grow([quantile(q[0], 0.1), quantile(q[1], 0.1), quantile(q[2], 0.1)]);
      grow([quantile(q[0], 0.9), quantile(q[1], 0.9), quantile(q[2], 0.9)]);
    }
    var empty = !isFinite(lo[0]);
    var center = empty ? [0, 0, 0]
                       : [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    var radius = empty ? 1 : Math.max(
        1e-6, 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
    // A camera's frustum: twice the median step between cameras, within
    // 0.4% and 2% of the scene.
    var steps = [];
    for (var c = 1; c < cams.length; ++c) {
      steps.push(Math.hypot(cams[c].c[0] - cams[c - 1].c[0], cams[c].c[1] - cams[c - 1].c[1],
                            cams[c].c[2] - cams[c - 1].c[2]));
    }
    steps.sort(function (u, t) { return u - t; });
    var size = Math.max(0.004 * radius,
                        Math.min(0.02 * radius, steps.length ? 2 * quantile(steps, 0.5) : 0));
    var home = {yaw: -0.9, pitch: 0.6, dist: 0.85 * radius / Math.sin(kFov / 2),
                target: center.slice()};
    var v = JSON.parse(JSON.stringify(home));
    var image = null;
    var point_rgb = [1, 3, 5].map(function (i) {
      return parseInt(data.colors.points.substr(i, 2), 16);
    });
    function draw() {
      var width = canvas.width, height = canvas.height;
      var cp = Math.cos(v.pitch), sp = Math.sin(v.pitch);
      var cy = Math.cos(v.yaw), sy = Math.sin(v.yaw);
      // Eye on a sphere around the target; f forward, s right, u up.
      var f = [-cp * cy, -cp * sy, -sp];
      var eye = [v.target[0] - v.dist * f[0], v.target[1] - v.dist * f[1],
                 v.target[2] - v.dist * f[2]];
      var s = [-sy, cy, 0];
      var u = [s[1] * f[2] - s[2] * f[1], s[2] * f[0] - s[0] * f[2], s[0] * f[1] - s[1] * f[0]];
      var focal = 0.5 * height / Math.tan(kFov / 2), near = 1e-3 * v.dist;
      function project(x, y, z) {
        var dx = x - eye[0], dy = y - eye[1], dz = z - eye[2];
        var depth = dx * f[0] + dy * f[1] + dz * f[2];
        if (depth < near) return null;
        return [width / 2 + focal * (dx * s[0] + dy * s[1] + dz * s[2]) / depth,
                height / 2 - focal * (dx * u[0] + dy * u[1] + dz * u[2]) / depth];
      }
      function inside(q) { return q[0] >= 0 && q[0] < width && q[1] >= 0 && q[1] < height; }
      // Points: 2 x 2 pixels on a white image, written directly (a
      // fillRect each is ten times slower without a GPU).
      if (!image || image.width !== width || image.height !== height) {
        image = ctx.createImageData(width, height);
      }
      var pix = image.data;
      pix.fill(255);
      var drawn_points = 0;
      for (var p = 0; p + 2 < points.length; p += 3) {
        var qp = project(points[p], points[p + 1], points[p + 2]);
        if (!qp || !inside(qp)) continue;
        ++drawn_points;
        var px = Math.round(qp[0]) - 1, py = Math.round(qp[1]) - 1;
        for (var yy = Math.max(0, py); yy < Math.min(height, py + 2); ++yy) {
          for (var xx = Math.max(0, px); xx < Math.min(width, px + 2); ++xx) {
            var at = 4 * (yy * width + xx);
            pix[at] = point_rgb[0]; pix[at + 1] = point_rgb[1]; pix[at + 2] = point_rgb[2];
          }
        }
      }
      ctx.putImageData(image, 0, 0);
      // Ground truth.
      if (gt.length >= 6) {
        ctx.strokeStyle = data.colors.ground_truth;
        ctx.lineWidth = 1;
        ctx.beginPath();
        var pen = false;
        for (var g = 0; g + 2 < gt.length; g += 3) {
          var qg = project(gt[g], gt[g + 1], gt[g + 2]);
          if (!qg) { pen = false; continue; }
          if (pen) { ctx.lineTo(qg[0], qg[1]); } else { ctx.moveTo(qg[0], qg[1]); }
          pen = true;
        }
        ctx.stroke();
      }
      // Cameras: a frustum each (apex at the centre, image plane ahead:
      // x right, y down, z forward), losses on top.
      var corners = [[-1.33, -1, 1.6], [1.33, -1, 1.6], [1.33, 1, 1.6], [-1.33, 1, 1.6]];
      var drawn_cameras = 0;
      ctx.lineWidth = 2;
      kDrawOrder.forEach(function (st) {
        [false, true].forEach(function (at_gt) {
          ctx.strokeStyle = data.colors[st];
          ctx.setLineDash(at_gt ? [4, 3] : []);
          ctx.beginPath();
          cams.forEach(function (c) {
            if (c.status !== st || c.gt !== at_gt) return;
            var apex = project(c.c[0], c.c[1], c.c[2]);
            if (!apex) return;
            var q = [];
            for (var j = 0; j < 4; ++j) {
              var d = mul(c.r, size * corners[j][0], size * corners[j][1], size * corners[j][2]);
              q.push(project(c.c[0] + d[0], c.c[1] + d[1], c.c[2] + d[2]));
              if (!q[j]) return;
            }
            if (inside(apex)) ++drawn_cameras;
            for (var e = 0; e < 4; ++e) {
              ctx.moveTo(apex[0], apex[1]); ctx.lineTo(q[e][0], q[e][1]);
              ctx.lineTo(q[(e + 1) % 4][0], q[(e + 1) % 4][1]);
            }
          });
          ctx.stroke();
        });
      });
      ctx.setLineDash([]);
      canvas.setAttribute('data-drawn-points', drawn_points);
      canvas.setAttribute('data-drawn-cameras', drawn_cameras);
      canvas.setAttribute('data-view', [v.yaw, v.pitch, v.dist].map(function (t) {
        return t.toFixed(4);
      }).join(' '));
      if (status) {
        status.textContent = drawn_points + ' of ' + view.points_shown + ' map points and ' +
            drawn_cameras + ' of ' + cams.length + ' cameras in view';
      }
    }
    var drag = null;
    canvas.addEventListener('mousedown', function (e) {
      drag = {x: e.clientX, y: e.clientY, pan: e.shiftKey};
      e.preventDefault();
    });
    window.addEventListener('mouseup', function () { drag = null; });
    window.addEventListener('mousemove', function (e) {
      if (!drag) return;
      var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
      drag.x = e.clientX; drag.y = e.clientY;
      if (drag.pan) {
        var scale = 2 * v.dist * Math.tan(kFov / 2) / canvas.clientHeight;
        var cy = Math.cos(v.yaw), sy = Math.sin(v.yaw);
        var cp = Math.cos(v.pitch), sp = Math.sin(v.pitch);
        // Right (-sy, cy, 0) and up (-sp cy, -sp sy, cp) of the view.
        v.target[0] += scale * (-dx * -sy + dy * -sp * cy);
        v.target[1] += scale * (-dx * cy + dy * -sp * sy);
        v.target[2] += scale * (dy * cp);
      } else {
        v.yaw -= 0.01 * dx;
        v.pitch = Math.max(-1.55, Math.min(1.55, v.pitch + 0.01 * dy));
      }
      draw();
    });
    canvas.addEventListener('wheel', function (e) {
      e.preventDefault();
      v.dist *= Math.exp(0.001 * Math.max(-500, Math.min(500, e.deltaY)));
      draw();
    }, {passive: false});
    canvas.addEventListener('dblclick', function () {
      v = JSON.parse(JSON.stringify(home));
      draw();
    });
    draw();
  });
})();
)js";

}  // namespace

std::string HtmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

const char* StatusColor(FrameStatus status) {
  switch (status) {
    case FrameStatus::kTracked:
      return "#2ca02c";
    case FrameStatus::kRecovered:
      return "#1f77b4";
    case FrameStatus::kLost:
      return "#d62728";
    case FrameStatus::kUnrecoverable:
      return "#9467bd";
  }
  return "#000000";
}

const char* ReasonColor(FailureReason reason) {
  switch (reason) {
    case FailureReason::kNone:
      return "#ffffff";
    case FailureReason::kNotInitialized:
      return "#bdbdbd";
    case FailureReason::kNoParallax:
      return "#ff7f0e";
    case FailureReason::kTooFewFeatures:
      return "#8c564b";
    case FailureReason::kTooFewMatches:
      return "#e377c2";
    case FailureReason::kTrackingFailed:
      return "#bcbd22";
    case FailureReason::kRelocalizationFailed:
      return "#17becf";
    case FailureReason::kUnreadableImage:
      return "#616161";
    case FailureReason::kPnpFailed:
      return "#393b79";
  }
  return "#000000";
}

const char* EventColor(EventType type) {
  switch (type) {
    case EventType::kInit:
      return "#000000";
    case EventType::kReinit:
      return "#8c564b";
    case EventType::kRelocalization:
      return "#17becf";
    case EventType::kLost:
      return "#ff7f0e";
    case EventType::kRecoveryStart:
      return "#9ecae1";
    case EventType::kRecoveryEnd:
      return "#08519c";
    case EventType::kResume:
      return "#969696";
    case EventType::kMapLoaded:
      return "#6a3d9a";
    case EventType::kLoop:
      return "#e7298a";
    case EventType::kMerge:
      return "#e6ab02";
  }
  return "#000000";
}

std::string RenderHtmlReport(const std::vector<ReportRun>& runs,
                             const HtmlReportOptions& options) {
  THROW_CHECK(!runs.empty());
  THROW_CHECK(options.Check());
  std::ostringstream s;
  s << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>"
    << HtmlEscape(options.title) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n";
  s << "<h1>" << HtmlEscape(options.title) << "</h1>\n";
  for (const ReportRun& r : runs) {
    s << "<div><b>" << HtmlEscape(r.label) << "</b></div>\n" << RunInputs(r);
  }

  s << "<h2 id=\"summary\">Summary</h2>\n" << SummaryTable(runs);
  s << "<p class=\"note\">TCR: trajectory completeness (online: tracked / frames; overall: "
       "(tracked + recovered) / frames). ATE and RPE after per-map alignment against the "
       "ground truth, as slamdb_eval computes them. Maps, keyframes, map points (not culled) and "
       "mean track time as slamdb_run's summary; maps at the end: the maps the run ends with, "
       "merged ones not counted (the database's maps_at_end view); merges: the map that moved "
       "\u2192 the map it moved into, at the keyframe that recognized it, and the scale between "
       "them; mean recover time over the frames the "
       "recovery worker processed. n/a: the figure does not apply (no ground truth, no "
       "aligned map, no recovered frame).";
  if (std::any_of(runs.begin(), runs.end(),
                  [](const ReportRun& r) { return r.has_ground_truth(); })) {
    s << " Window scale max / min, displacement error and short stretches: slamdb_eval's scale "
         "consistency, under one alignment over every map (per run: Scale over time).";
  }
  s << "</p>\n";

  s << "<h2 id=\"status\">Frame status</h2>\n" << Legend() << OverviewSvg(runs);

  for (size_t k = 0; k < runs.size(); ++k) {
    const ReportRun& r = runs[k];
    s << "<section class=\"run\" id=\"run-" << k << "\">\n<h2>" << HtmlEscape(r.label)
      << "</h2>\n";
    s << "<h3>Trajectory</h3>\n" << TrajectorySection(r, k);
    s << "<h3>3-D view</h3>\n" << View3dSection(r, k);
    s << "<h3>Timeline</h3>\n" << TimelineSvg(r, k);
    if (r.has_ground_truth()) s << "<h3>Scale over time</h3>\n" << ScaleSection(r, k);
    s << "<h3>Loss stretches</h3>\n" << StretchTable(r);
    s << "<h3>Maps</h3>\n" << MapTable(r);
    s << "<h3>Events</h3>\n" << EventTable(r);
    s << "</section>\n";
  }
  s << "<div id=\"tip\"></div>\n";
  s << "<script type=\"application/json\" id=\"slamdb-report-data\">" << DataJson(runs)
    << "</script>\n";
  s << "<script>" << kScript << kViewerScript << "</script>\n</body>\n</html>\n";
  return s.str();
}

}  // namespace slamdb
