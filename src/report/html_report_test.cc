#include "report/html_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <regex>
#include <string>

#include "report/report_test_util.h"
#include "util/check.h"

namespace slamdb {
namespace {

// The shortest of %.15g-%.17g that reads back as exactly `v` (as the report
// writes its figures).
std::string ExactText(double v) {
  char buf[32];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof(buf), "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return std::string(buf);
}

using test::MakeEvaluation;
using test::MakeSource;

const std::string kPattern = "LLLTTTTTTTTTTRRRLLTTTTTTTTTTUUTTTTTTTTTTL";

size_t Occurrences(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) {
    ++n;
  }
  return n;
}

ReportRun MakeRun(const std::string& pattern, bool ground_truth, const std::string& label) {
  const ReportSource source = MakeSource(pattern);
  return BuildReportRun(source, MakeEvaluation(source, ground_truth), label);
}

// The data-value of the summary cell `key` in column `column` (0-based).
std::string SummaryValue(const std::string& html, const std::string& key, size_t column) {
  const std::string needle = "data-key=\"" + key + "\" data-value=\"";
  size_t at = html.find(needle);
  for (size_t k = 0; k < column && at != std::string::npos; ++k) {
    at = html.find(needle, at + 1);
  }
  if (at == std::string::npos) return "<missing>";
  const size_t begin = at + needle.size();
  return html.substr(begin, html.find('"', begin) - begin);
}

TEST(HtmlEscape, EscapesMarkupAndQuotes) {
  EXPECT_EQ(HtmlEscape("a<b>&\"c\"'d'"), "a&lt;b&gt;&amp;&quot;c&quot;&#39;d&#39;");
  EXPECT_EQ(HtmlEscape("plain/path_1.db"), "plain/path_1.db");
}

TEST(RenderHtmlReport, IsSelfContainedAndDeterministic) {
  const std::vector<ReportRun> runs = {MakeRun(kPattern, true, "A: with.db"),
                                       MakeRun(kPattern, false, "B: without.db")};
  const std::string html = RenderHtmlReport(runs, {});
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  EXPECT_EQ(html, RenderHtmlReport(runs, {}));
  // No resource from elsewhere: the only URL is the SVG namespace.
  const std::string without_ns =
      std::regex_replace(html, std::regex("xmlns=\"http://www.w3.org/2000/svg\""), "");
  EXPECT_EQ(without_ns.find("http:"), std::string::npos);
  EXPECT_EQ(without_ns.find("https:"), std::string::npos);
  EXPECT_EQ(html.find(" src="), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
}

TEST(RenderHtmlReport, EscapesEveryInputText) {
  ReportSource source = MakeSource(kPattern);
  source.db_path = "runs/<b>x&y</b>.db";
  source.events.push_back({EventType::kLost, 16, 0, "</script><script>alert(1)</script>"});
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, false), "<i>label</i>");
  HtmlReportOptions options;
  options.title = "T & <u>";
  const std::string html = RenderHtmlReport({run}, options);
  EXPECT_EQ(html.find("<b>x"), std::string::npos);
  EXPECT_NE(html.find("runs/&lt;b&gt;x&amp;y&lt;/b&gt;.db"), std::string::npos);
  EXPECT_EQ(html.find("<i>label"), std::string::npos);
  EXPECT_EQ(html.find("<u>"), std::string::npos);
  EXPECT_NE(html.find("<title>T &amp; &lt;u&gt;</title>"), std::string::npos);
  // Exactly the page's own two scripts, whatever the details say.
  EXPECT_EQ(Occurrences(html, "<script"), 2u);
  EXPECT_EQ(Occurrences(html, "</script>"), 2u);
  EXPECT_NE(html.find("\\u003cb>x&y\\u003c/b>.db"), std::string::npos);  // In the JSON.
}

TEST(RenderHtmlReport, DrawsEveryFrameInItsStatusColour) {
  const ReportRun run = MakeRun(kPattern, true, "run");
  const std::string html = RenderHtmlReport({run}, {});
  for (const auto& [status, c] :
       std::vector<std::pair<std::string, char>>{{"tracked", 'T'}, {"recovered", 'R'},
                                                 {"lost", 'L'}, {"unrecoverable", 'U'}}) {
    const size_t n = std::count(kPattern.begin(), kPattern.end(), c);
    // Top and side view: one marker per frame (all have a ground-truth pose).
    EXPECT_EQ(Occurrences(html, "<circle class=\"pt st-" + status), 2 * n) << status;
  }
  // Frames without a pose are hollow, at their ground-truth position.
  EXPECT_EQ(Occurrences(html, "gtpos\""), 2u * (std::count(kPattern.begin(), kPattern.end(), 'L') +
                                                std::count(kPattern.begin(), kPattern.end(), 'U')));
  // Status bands (overview and timeline): one rect per run of equal status
  // and reasons: L T R L T U T L -> 8 each.
  EXPECT_EQ(Occurrences(html, "<rect class=\"st st-"), 2u * 8);
  EXPECT_EQ(Occurrences(html, "<rect class=\"st st-lost\""), 2u * 3);
  EXPECT_NE(html.find("fill=\"" + std::string(StatusColor(FrameStatus::kRecovered)) + "\""),
            std::string::npos);
  // A keyframe tick per keyframe, an event tick per event.
  EXPECT_EQ(Occurrences(html, "<line class=\"kf "), static_cast<size_t>(run.figures.keyframes));
  EXPECT_EQ(Occurrences(html, "<line class=\"ev ev-"), run.events.size());
  EXPECT_EQ(Occurrences(html, "<polyline class=\"gt\""), 2u);
  EXPECT_EQ(Occurrences(html, "<polyline class=\"track-ms\""), 1u);
  // The loss stretches and the events are listed.
  EXPECT_EQ(Occurrences(html, "<td>init at frame 3</td>"), 1u);
  EXPECT_EQ(Occurrences(html, "<tr class=\"event ev-init\">"), 1u);
}

TEST(RenderHtmlReport, SummaryTableHasOneColumnPerRunWithTheExactFigures) {
  const ReportRun a = MakeRun(kPattern, true, "A: with.db");
  const ReportRun b = MakeRun("LLLLLTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTTT", true, "B: without.db");
  const std::string html = RenderHtmlReport({a, b}, {});
  EXPECT_NE(html.find("<th>A: with.db</th><th>B: without.db</th>"), std::string::npos);
  for (size_t k = 0; k < 2; ++k) {
    const ReportFigures& f = (k == 0 ? a : b).figures;
    EXPECT_EQ(SummaryValue(html, "online_tcr", k), ExactText(*f.online_tcr)) << k;
    EXPECT_EQ(SummaryValue(html, "overall_tcr", k), ExactText(*f.overall_tcr)) << k;
    EXPECT_EQ(SummaryValue(html, "ate_rmse_m", k), ExactText(*f.ate_rmse_m)) << k;
    EXPECT_EQ(SummaryValue(html, "rpe_trans_rmse_m", k), ExactText(*f.rpe_trans_rmse_m)) << k;
    EXPECT_EQ(SummaryValue(html, "keyframes", k), std::to_string(f.keyframes)) << k;
    EXPECT_EQ(SummaryValue(html, "map_points", k), std::to_string(f.map_points)) << k;
    EXPECT_EQ(SummaryValue(html, "mean_track_ms", k), ExactText(*f.mean_track_ms)) << k;
  }
  // B has no recovered frame: n/a, and an empty data-value.
  EXPECT_EQ(SummaryValue(html, "mean_recover_ms", 1), "");
  // Both runs' figures are in the embedded JSON.
  EXPECT_EQ(Occurrences(html, "\"figures\":"), 2u);
}

// kPattern's run with map 1 (made at frame 18) merged into map 0 at its
// keyframe 25, which recognized keyframe 10, and a loop at keyframe 35.
ReportSource MakeSourceWithLoopAndMerge() {
  ReportSource source = MakeSource(kPattern);
  source.maps.push_back({1, 18, MapReason::kReinit});
  source.events.push_back({EventType::kMerge, 25, 0, "map 1 into map 0"});
  source.events.push_back({EventType::kLoop, 35, 0, "sees keyframe 5"});
  MapMergeRecord merge;
  merge.from_map_id = 1;
  merge.into_map_id = 0;
  merge.frame_id = 25;
  merge.into_keyframe_id = 10;
  merge.into_from_from.scale = 1.25;
  merge.num_inliers = 42;
  source.merges.push_back(merge);
  return source;
}

TEST(RenderHtmlReport, MarksLoopsAndMergesOnTheTrajectoriesAndTheTimeline) {
  const ReportSource source = MakeSourceWithLoopAndMerge();
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, true), "run");
  const std::string html = RenderHtmlReport({run}, {});
  // Top view, side view and timeline: one marker each, at the event's frame.
  EXPECT_EQ(Occurrences(html, "<path class=\"mk mk-loop\""), 3u);
  EXPECT_EQ(Occurrences(html, "<path class=\"mk mk-merge\""), 3u);
  EXPECT_EQ(Occurrences(html, "data-frame=\"35\""), 3u);
  EXPECT_EQ(Occurrences(html, "data-frame=\"25\""), 3u);
  EXPECT_NE(html.find("fill=\"" + std::string(EventColor(EventType::kMerge)) + "\""),
            std::string::npos);
  // The merge's link to the keyframe it recognized (both plots), its line
  // across the timeline, and the event ticks as before.
  EXPECT_EQ(Occurrences(html, "<line class=\"mk-link\""), 2u);
  EXPECT_EQ(Occurrences(html, "<line class=\"mkline\""), 1u);
  EXPECT_EQ(Occurrences(html, "<line class=\"ev ev-"), run.events.size());
  EXPECT_EQ(Occurrences(html, "<line class=\"ev ev-merge\""), 1u);
  EXPECT_NE(html.find("keyframe 25 recognized keyframe 10 of map 0, 42 inliers"),
            std::string::npos);
  // A legend entry (page legend and trajectory section), and no extra SVG.
  EXPECT_EQ(Occurrences(html, "<span class=\"mksw mksw-merge\""), 2u);
  EXPECT_EQ(Occurrences(html, "<span class=\"mksw mksw-loop\""), 2u);
  EXPECT_EQ(Occurrences(html, "<svg "), 4u);
  // The summary: maps at the end and the merges; the map table.
  EXPECT_EQ(SummaryValue(html, "maps_at_end", 0), "1");
  EXPECT_EQ(SummaryValue(html, "merges", 0), "1");
  EXPECT_NE(html.find(">map 1 \u2192 0 at frame 25 (scale 1.2500)</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>map 0 at frame 25</td>"), std::string::npos);
  EXPECT_NE(html.find("\"maps_at_end\":1"), std::string::npos);
  EXPECT_NE(html.find("\"merges\":[{\"from_map_id\":1,\"into_map_id\":0,\"frame_id\":25,"),
            std::string::npos);
}

TEST(RenderHtmlReport, MarkersOfFramesWithoutAPositionAreOnTheTimelineOnly) {
  ReportSource source = MakeSourceWithLoopAndMerge();
  source.events.push_back({EventType::kLoop, 1, 0, ""});  // Lost: no pose, no GT.
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, false), "run");
  const std::string html = RenderHtmlReport({run}, {});
  EXPECT_EQ(Occurrences(html, "<path class=\"mk mk-loop\""), 2u + 2u);
  EXPECT_EQ(Occurrences(html, "data-frame=\"1\""), 1u);
  EXPECT_EQ(Occurrences(html, "<path class=\"mk mk-merge\""), 3u);
  // Without merges: "none", and no marker.
  const std::string plain = RenderHtmlReport({MakeRun(kPattern, false, "plain")}, {});
  EXPECT_EQ(Occurrences(plain, "<path class=\"mk "), 0u);
  EXPECT_EQ(SummaryValue(plain, "merges", 0), "0");
  EXPECT_NE(plain.find(">none</td>"), std::string::npos);
}

// The value of "key" (a string) in the "view3d" object of run `k`.
std::string View3dString(const std::string& html, size_t k, const std::string& key) {
  size_t at = html.find("\"view3d\":{");
  for (size_t i = 0; i < k && at != std::string::npos; ++i) at = html.find("\"view3d\":{", at + 1);
  if (at == std::string::npos) return "<missing>";
  const std::string needle = "\"" + key + "\":\"";
  const size_t begin = html.find(needle, at);
  if (begin == std::string::npos) return "<missing>";
  const size_t b = begin + needle.size();
  return html.substr(b, html.find('"', b) - b);
}

// Base64 of little-endian float32s back to floats (test only).
std::vector<float> DecodeFloats(const std::string& b64) {
  static const std::string kAlphabet =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<uint8_t> bytes;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : b64) {
    if (c == '=') break;
    const size_t v = kAlphabet.find(c);
    if (v == std::string::npos) ADD_FAILURE() << "not base64: " << c;
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes.push_back(static_cast<uint8_t>(acc >> bits));
    }
  }
  EXPECT_EQ(bytes.size() % 4, 0u);
  std::vector<float> out(bytes.size() / 4);
  for (size_t i = 0; i < out.size(); ++i) {
    const uint32_t u = uint32_t{bytes[4 * i]} | uint32_t{bytes[4 * i + 1]} << 8 |
                       uint32_t{bytes[4 * i + 2]} << 16 | uint32_t{bytes[4 * i + 3]} << 24;
    std::memcpy(&out[i], &u, 4);
  }
  return out;
}

TEST(RenderHtmlReport, Has3dViewWithItsPointsAndCamerasPerRun) {
  const ReportRun a = MakeRun(kPattern, true, "A");
  const ReportRun b = MakeRun(kPattern, false, "B");
  const std::string html = RenderHtmlReport({a, b}, {});
  EXPECT_EQ(Occurrences(html, "<canvas class=\"view3d\" data-run=\""), 2u);
  EXPECT_NE(html.find("<canvas class=\"view3d\" data-run=\"1\""), std::string::npos);
  EXPECT_EQ(Occurrences(html, "<div class=\"view3d-status\""), 2u);
  EXPECT_EQ(Occurrences(html, "\"view3d\":{"), 2u);
  // The viewer is in the page's script.
  EXPECT_NE(html.find("querySelectorAll('canvas.view3d')"), std::string::npos);
  for (size_t k = 0; k < 2; ++k) {
    const ReportRun& run = k == 0 ? a : b;
    // The points, exactly as float32.
    const std::vector<float> points = DecodeFloats(View3dString(html, k, "points"));
    ASSERT_EQ(points.size(), 3 * run.cloud.positions.size()) << k;
    ASSERT_FALSE(run.cloud.positions.empty());
    for (size_t i = 0; i < run.cloud.positions.size(); ++i) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(points[3 * i + c], static_cast<float>(run.cloud.positions[i][c]))
            << k << " " << i;
      }
    }
    // A camera per frame: position and rotation, NaN for frames not drawn.
    const std::vector<float> cameras = DecodeFloats(View3dString(html, k, "cameras"));
    ASSERT_EQ(cameras.size(), 7 * run.frames.size()) << k;
    for (size_t i = 0; i < run.frames.size(); ++i) {
      const ReportFrame& f = run.frames[i];
      if (f.position_source == PlotPosition::kNone) {
        EXPECT_TRUE(std::isnan(cameras[7 * i])) << k << " " << i;
        continue;
      }
      EXPECT_EQ(cameras[7 * i], static_cast<float>(f.position.x())) << k << " " << i;
      EXPECT_EQ(cameras[7 * i + 2], static_cast<float>(f.position.z())) << k << " " << i;
      EXPECT_EQ(cameras[7 * i + 3], static_cast<float>(f.rotation.w())) << k << " " << i;
      EXPECT_EQ(cameras[7 * i + 6], static_cast<float>(f.rotation.z())) << k << " " << i;
    }
    EXPECT_EQ(DecodeFloats(View3dString(html, k, "ground_truth")).size(),
              3 * run.ground_truth_positions.size());
    // The page says how many points it shows of how many.
    const std::string note = "Map points: " + std::to_string(run.cloud.positions.size()) +
                             " shown of " + std::to_string(run.cloud.points) + " not culled";
    EXPECT_NE(html.find(note), std::string::npos) << note;
  }
  // Every frame drawn with ground truth; only the posed ones without.
  EXPECT_NE(html.find("data-cameras=\"" + std::to_string(kPattern.size()) + "\""),
            std::string::npos);
  const size_t posed = std::count(kPattern.begin(), kPattern.end(), 'T') +
                       std::count(kPattern.begin(), kPattern.end(), 'R');
  EXPECT_NE(html.find("data-cameras=\"" + std::to_string(posed) + "\""), std::string::npos);
  // The status colours the viewer draws with.
  EXPECT_NE(html.find("\"colors\":{\"tracked\":\"" +
                      std::string(StatusColor(FrameStatus::kTracked))),
            std::string::npos);
}

// A run with more points than the view keeps: kReportViewMaxPoints shown,
// said so on the page, and the page grows by the float32 data only (12 bytes
// a point in base64: 16 characters).
TEST(RenderHtmlReport, The3dViewKeepsThePageSmall) {
  ReportSource source = MakeSource(kPattern);
  const std::string before = RenderHtmlReport(
      {BuildReportRun(source, MakeEvaluation(source, true), "run")}, {});
  const size_t n = 3 * kReportViewMaxPoints;
  for (size_t i = source.points.size(); i < n; ++i) {
    MapPointRecord p;
    p.point_id = static_cast<point3d_t>(i);
    p.map_id = 0;
    p.created_frame_id = 40;
    p.position = Eigen::Vector3d(0.001 * i, std::sin(0.01 * i), 2.0);
    source.points.push_back(p);
  }
  const ReportRun run = BuildReportRun(source, MakeEvaluation(source, true), "run");
  ASSERT_EQ(run.cloud.positions.size(), kReportViewMaxPoints);
  const std::string html = RenderHtmlReport({run}, {});
  EXPECT_EQ(DecodeFloats(View3dString(html, 0, "points")).size(), 3 * kReportViewMaxPoints);
  EXPECT_NE(html.find("Map points: " + std::to_string(kReportViewMaxPoints) + " shown of " +
                      std::to_string(run.cloud.points) + " not culled, an even subsample of " +
                      std::to_string(run.cloud.drawable)),
            std::string::npos);
  EXPECT_LE(html.size() - before.size(), 16 * kReportViewMaxPoints + 200);
  std::printf("page: %zu bytes without map points, %zu with %zu shown\n", before.size(),
              html.size(), kReportViewMaxPoints);
}

// 400 matched poses (4 windows of 100) between lost frames; from frame 215
// on, the estimate's scale is a quarter: the ground truth over it 4 times.
const std::string kDriftPattern =
    std::string(5, 'L') + std::string(200, 'T') + std::string(10, 'L') + std::string(200, 'T');

ReportRun MakeDriftRun(double drift) {
  const ReportSource source = MakeSource(kDriftPattern, drift, 215);
  return BuildReportRun(source, MakeEvaluation(source, true), "drift");
}

// A drawn window of the scale plot.
struct DrawnWindow {
  std::string cls;
  double y = 0;
  double x1 = 0, x2 = 0;
  int first = 0, last = 0;
  double rel = 0;
};

std::vector<DrawnWindow> DrawnWindows(const std::string& html) {
  const std::regex segment(
      "<line class=\"(ws[^\"]*)\" x1=\"([-0-9.]+)\" y1=\"([-0-9.]+)\" x2=\"([-0-9.]+)\" "
      "y2=\"([-0-9.]+)\"[^>]* data-first=\"(\\d+)\" data-last=\"(\\d+)\" data-scale=\"[^\"]+\" "
      "data-rel=\"([^\"]+)\"");
  std::vector<DrawnWindow> out;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), segment);
       it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    EXPECT_EQ(m[3].str(), m[5].str());  // Horizontal.
    out.push_back({m[1].str(), std::stod(m[3].str()), std::stod(m[2].str()),
                   std::stod(m[4].str()), std::stoi(m[6].str()), std::stoi(m[7].str()),
                   std::stod(m[8].str())});
  }
  return out;
}

TEST(RenderHtmlReport, PlotsTheWindowScalesOfARunWhoseScaleChangesHalfway) {
  const ReportRun run = MakeDriftRun(0.25);
  const std::string html = RenderHtmlReport({run}, {});
  EXPECT_EQ(Occurrences(html, "<h3>Scale over time</h3>"), 1u);
  EXPECT_EQ(Occurrences(html, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"1160.00\""
                              " height=\"244.00\" viewBox=\"0 0 1160.00 244.00\" class=\"winscale\""),
            1u);
  const std::vector<DrawnWindow> drawn = DrawnWindows(html);
  ASSERT_EQ(drawn.size(), 4u);
  const std::vector<std::pair<int, int>> frames = {{5, 104}, {105, 204}, {215, 314}, {315, 414}};
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(drawn[k].first, frames[k].first) << k;
    EXPECT_EQ(drawn[k].last, frames[k].second) << k;
    EXPECT_DOUBLE_EQ(drawn[k].rel, *run.window_scales[k].relative_scale) << k;
    // From its first frame's left edge to its last frame's right edge of
    // the timeline's frame axis (415 frames over 994 px from x = 150).
    const double dx = (1160.0 - 150 - 16) / 415;
    EXPECT_NEAR(drawn[k].x1, 150 + frames[k].first * dx, 0.01) << k;
    EXPECT_NEAR(drawn[k].x2, 150 + (frames[k].second + 1) * dx, 0.01) << k;
    // Outside 1/1.5 .. 1.5 in red.
    const bool out = drawn[k].rel > 1.5 || drawn[k].rel < 1 / 1.5;
    EXPECT_EQ(drawn[k].cls, out ? "ws ws-out" : "ws") << k;
  }
  // The change: the second half 4 times the first, drawn higher (log axis:
  // equal ratios, equal heights).
  EXPECT_NEAR(drawn[0].rel, drawn[1].rel, 1e-9);
  EXPECT_NEAR(drawn[2].rel / drawn[1].rel, 4.0, 1e-9);
  EXPECT_NEAR(drawn[2].y, drawn[3].y, 0.011);
  EXPECT_LT(drawn[2].y, drawn[1].y - 20);
  // Each at its value on the log axis of the plot (data-ylo at the bottom,
  // y = 210, data-yhi at the top, y = 10), as the dashed line at 1.
  std::smatch axis;
  ASSERT_TRUE(std::regex_search(
      html, axis, std::regex("class=\"winscale\"[^>]* data-ylo=\"([^\"]+)\" data-yhi=\"([^\"]+)\"")));
  const double lo = std::stod(axis[1].str()), hi = std::stod(axis[2].str());
  const auto y_of = [&](double v) {
    return 10 + 200 * (std::log(hi) - std::log(v)) / (std::log(hi) - std::log(lo));
  };
  EXPECT_LT(lo, std::min(drawn[0].rel, 1 / 1.5));
  EXPECT_GT(hi, std::max(drawn[3].rel, 1.5));
  for (size_t k = 0; k < 4; ++k) EXPECT_NEAR(drawn[k].y, y_of(drawn[k].rel), 0.006) << k;
  std::smatch one;
  ASSERT_TRUE(std::regex_search(
      html, one, std::regex("<line class=\"ws-one\" x1=\"[-0-9.]+\" y1=\"([-0-9.]+)\"[^>]*"
                            "stroke-dasharray=\"6,4\"")));
  EXPECT_NEAR(std::stod(one[1].str()), y_of(1), 0.006);
  EXPECT_EQ(Occurrences(html, "<line class=\"ws-bound\""), 2u);
  // The summary's figures, exactly.
  EXPECT_EQ(SummaryValue(html, "window_scale_ratio", 0), ExactText(*run.figures.window_scale_ratio));
  EXPECT_NEAR(*run.figures.window_scale_ratio, 4.0, 1e-9);
  EXPECT_EQ(SummaryValue(html, "displacement_rmse_m", 0),
            ExactText(*run.figures.displacement_rmse_m));
  EXPECT_EQ(SummaryValue(html, "short_stretch_share", 0),
            ExactText(*run.figures.short_stretch_share));
  EXPECT_NE(html.find("<th>RMS displacement error over 1 s [m]</th>"), std::string::npos);
  EXPECT_NE(html.find("<th>1-s stretches under half the true displacement</th>"),
            std::string::npos);
  // And in the embedded JSON.
  EXPECT_NE(html.find("\"window_scale_ratio\":" + ExactText(*run.figures.window_scale_ratio)),
            std::string::npos);
  EXPECT_EQ(Occurrences(html, "\"relative_scale\":"), 4u);
}

TEST(RenderHtmlReport, NoScaleSectionWithoutGroundTruthAndOneLineForFewWindows) {
  const ReportSource source = MakeSource(kDriftPattern, 0.25, 215);
  const ReportRun no_gt = BuildReportRun(source, MakeEvaluation(source, false), "no gt");
  const std::string html = RenderHtmlReport({no_gt}, {});
  EXPECT_EQ(html.find("Scale over time"), std::string::npos);
  EXPECT_EQ(html.find("winscale"), std::string::npos);
  EXPECT_EQ(html.find("ws-none"), std::string::npos);
  EXPECT_EQ(html.find("data-key=\"window_scale_ratio\""), std::string::npos);
  EXPECT_NE(html.find("\"window_scales\":[]"), std::string::npos);

  // Side by side with a run with ground truth: the rows for both (n/a for
  // the one without), the plot for the one with.
  const std::string ab = RenderHtmlReport({MakeDriftRun(0.25), no_gt}, {});
  EXPECT_EQ(Occurrences(ab, "<h3>Scale over time</h3>"), 1u);
  EXPECT_EQ(Occurrences(ab, "class=\"winscale\""), 1u);
  EXPECT_EQ(SummaryValue(ab, "window_scale_ratio", 1), "");
  EXPECT_EQ(DrawnWindows(ab).size(), 4u);

  // kPattern: 33 matched poses, one window: one line, no plot.
  const std::string few = RenderHtmlReport({MakeRun(kPattern, true, "few")}, {});
  EXPECT_EQ(Occurrences(few, "<h3>Scale over time</h3>"), 1u);
  EXPECT_EQ(few.find("winscale"), std::string::npos);
  EXPECT_EQ(Occurrences(few, "<p class=\"note ws-none\">Fewer than 2 windows of 100 matched "
                             "poses with a scale (33 poses matched, 1 window with a scale)"),
            1u);
  EXPECT_EQ(SummaryValue(few, "window_scale_ratio", 0), "");
}

TEST(RenderHtmlReport, RunsWithoutFramesOrGroundTruth) {
  const ReportSource empty;
  ReportEvaluation eval;
  const ReportRun run = BuildReportRun(empty, eval, "empty");
  const std::string html = RenderHtmlReport({run}, {});
  EXPECT_NE(html.find("no frame to draw"), std::string::npos);
  EXPECT_NE(html.find("The tracker tracked every frame."), std::string::npos);
  const std::string no_gt = RenderHtmlReport({MakeRun(kPattern, false, "run")}, {});
  EXPECT_NE(no_gt.find("No ground truth"), std::string::npos);
  EXPECT_EQ(Occurrences(no_gt, "gtpos\""), 0u);
  EXPECT_THROW(RenderHtmlReport({}, {}), CheckError);
}

}  // namespace
}  // namespace slamdb
