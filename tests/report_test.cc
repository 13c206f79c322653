// slamdb_report end to end (issue 6): slamdb_run with and without recovery on
// the shipped sample with 30 frames of pure rotation in front (and on a
// perturbed prefix of a real sequence of SLAMDB_SHARED_DATA_DIR, skipped when
// absent), the A/B report of the two databases, its figures against
// slamdb_eval --json and slamdb_run's summary, and the page in headless
// Chromium (skipped when chromium is not installed): no console message,
// status colours drawn in the screenshot, SVG elements counted in the DOM
// after the scripts ran, the 3-D view drawn (its canvas's pixels) and turned
// by a drag. Plus the tool's user errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "report/html_report.h"
#include "temp_dir_test.h"
#include "test_util.h"
#include "util/output_path.h"
#include "test_paths.h"

namespace slamdb {
namespace {

namespace fs = std::filesystem;

const std::string kSample = std::string(SLAMDB_SOURCE_DIR) + "/data/synth_room";
const std::string kShared = SLAMDB_SHARED_DATA_DIR;
const std::string kChromium = SLAMDB_CHROMIUM;

bool HaveChromium() { return !kChromium.empty() && ::access(kChromium.c_str(), X_OK) == 0; }

CommandResult Tool(const std::string& name, const std::string& args) {
  return RunCommand(std::string(SLAMDB_TOOLS_DIR) + "/" + name + " " + args + " 2>&1");
}

size_t Occurrences(const std::string& text, const std::string& needle) {
  size_t n = 0;
  for (size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) {
    ++n;
  }
  return n;
}

// The raw value of "key" in a flat JSON object (number, null, true, false or
// a string with its quotes); "<missing>" when absent.
std::string JsonToken(const std::string& json, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = json.find(needle);
  if (at == std::string::npos) return "<missing>";
  size_t begin = at + needle.size();
  while (begin < json.size() && json[begin] == ' ') ++begin;
  size_t end = begin;
  while (end < json.size() && json[end] != ',' && json[end] != '}' && json[end] != '\n') ++end;
  return json.substr(begin, end - begin);
}

// The "figures" object of run `k` in the report's embedded data.
std::string ReportFigures(const std::string& html, size_t k) {
  size_t at = html.find("\"figures\":{");
  for (size_t i = 0; i < k && at != std::string::npos; ++i) at = html.find("\"figures\":{", at + 1);
  if (at == std::string::npos) return "";
  return html.substr(at, html.find('}', at) - at + 1);
}

// The per-frame statuses of run `k` in the report's embedded data.
std::vector<std::string> FrameStatuses(const std::string& html, size_t k) {
  size_t at = html.find("\"frames\":{");
  for (size_t i = 0; i < k && at != std::string::npos; ++i) at = html.find("\"frames\":{", at + 1);
  std::vector<std::string> statuses;
  if (at == std::string::npos) return statuses;
  const size_t begin = html.find("\"status\":[", at) + 10;
  std::istringstream list(html.substr(begin, html.find(']', begin) - begin));
  std::string item;
  while (std::getline(list, item, ',')) statuses.push_back(item.substr(1, item.size() - 2));
  return statuses;
}

// A script appended to a copy of a report (test only): hovers frame `frame`
// on the overview and on the first timeline, and a trajectory marker of it,
// and keeps each tooltip's text in an attribute of <body> for --dump-dom.
std::string TooltipProbe(int frame) {
  return "<script>\n(function () {\n"
         "  var tip = document.getElementById('tip');\n"
         "  function keep(name) { document.body.setAttribute(name, tip.textContent); }\n"
         "  function hover(selector, name) {\n"
         "    var svg = document.querySelector(selector), box = svg.getBoundingClientRect();\n"
         "    var x = Number(svg.getAttribute('data-x0')) + (" + std::to_string(frame) +
         " + 0.5) * Number(svg.getAttribute('data-dx'));\n"
         "    svg.dispatchEvent(new MouseEvent('mousemove', {clientX: box.left + x, "
         "clientY: box.top + 20, bubbles: true}));\n"
         "    keep(name);\n"
         "  }\n"
         "  hover('svg[data-timeline=\"overview\"]', 'data-overview-tip');\n"
         "  hover('svg[data-timeline=\"run\"]', 'data-timeline-tip');\n"
         "  document.querySelector('svg[data-traj] circle[data-f=\"" + std::to_string(frame) +
         "\"]').dispatchEvent(new MouseEvent('mouseover', {bubbles: true}));\n"
         "  keep('data-marker-tip');\n"
         "  tip.style.display = 'none';\n"
         "})();\n</script>\n";
}

// A script appended to a copy of a report (test only): counts the pixels of
// each 3-D view canvas in the page's status and point colours (within 12 per
// channel) as the viewer drew them on load, then drags on it and turns the
// wheel, and keeps in attributes of the canvas what the viewer drew first
// and whether the drag and the wheel changed the view and the picture.
std::string View3dProbe() {
  return R"js(<script>
(function () {
  var data = JSON.parse(document.getElementById('slamdb-report-data').textContent);
  var keys = ['tracked', 'recovered', 'lost', 'unrecoverable', 'points'];
  var targets = keys.map(function (key) {
    var hex = data.colors[key];
    return [1, 3, 5].map(function (i) { return parseInt(hex.substr(i, 2), 16); });
  });
  Array.prototype.forEach.call(document.querySelectorAll('canvas.view3d'), function (canvas) {
    var px = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    var counts = keys.map(function () { return 0; });
    for (var i = 0; i < px.length; i += 4) {
      for (var k = 0; k < keys.length; ++k) {
        var t = targets[k];
        if (Math.abs(px[i] - t[0]) <= 12 && Math.abs(px[i + 1] - t[1]) <= 12 &&
            Math.abs(px[i + 2] - t[2]) <= 12) {
          ++counts[k];
          break;
        }
      }
    }
    keys.forEach(function (key, k) { canvas.setAttribute('data-px-' + key, counts[k]); });
    canvas.setAttribute('data-first-points', canvas.getAttribute('data-drawn-points'));
    canvas.setAttribute('data-first-cameras', canvas.getAttribute('data-drawn-cameras'));
    var picture = canvas.toDataURL(), view = canvas.getAttribute('data-view');
    var box = canvas.getBoundingClientRect(), x = box.left + 100, y = box.top + 100;
    canvas.dispatchEvent(new MouseEvent('mousedown', {clientX: x, clientY: y, bubbles: true}));
    window.dispatchEvent(new MouseEvent('mousemove', {clientX: x + 120, clientY: y + 40}));
    window.dispatchEvent(new MouseEvent('mouseup', {clientX: x + 120, clientY: y + 40}));
    canvas.setAttribute('data-drag', (canvas.getAttribute('data-view') !== view ? 'view' : 'same') +
                        (canvas.toDataURL() !== picture ? ' redrawn' : ' not redrawn'));
    var dragged = canvas.getAttribute('data-view');
    canvas.dispatchEvent(new WheelEvent('wheel', {deltaY: 300, clientX: x, clientY: y,
                                                  bubbles: true, cancelable: true}));
    canvas.setAttribute('data-views', view + ' | ' + dragged + ' | ' +
                        canvas.getAttribute('data-view'));
  });
})();
</script>
)js";
}

// The attributes of the 3-D view canvas of run `k` in a DOM dump.
std::string CanvasTag(const std::string& dom, int k) {
  const size_t at = dom.find("<canvas class=\"view3d\" data-run=\"" + std::to_string(k) + "\"");
  if (at == std::string::npos) return "";
  return dom.substr(at, dom.find('>', at) - at);
}

// The value of attribute `name` in `tag`; "" when absent.
std::string Attribute(const std::string& tag, const std::string& name) {
  const std::string needle = " " + name + "=\"";
  const size_t at = tag.find(needle);
  if (at == std::string::npos) return "";
  const size_t begin = at + needle.size();
  return tag.substr(begin, tag.find('"', begin) - begin);
}

int IntAttribute(const std::string& tag, const std::string& name) {
  const std::string v = Attribute(tag, name);
  return v.empty() ? -1 : std::stoi(v);
}

// The view3d-note's attribute `name` of run `k` in the page.
int NoteAttribute(const std::string& html, int k, const std::string& name) {
  size_t at = html.find("<p class=\"note view3d-note\"");
  for (int i = 0; i < k && at != std::string::npos; ++i) {
    at = html.find("<p class=\"note view3d-note\"", at + 1);
  }
  if (at == std::string::npos) return -1;
  return IntAttribute(html.substr(at, html.find('>', at) - at), name);
}

// Pixels of `image` (BGR) within `tolerance` per channel of "#rrggbb".
int CountColor(const cv::Mat& image, const std::string& hex, int tolerance = 12) {
  const int r = std::stoi(hex.substr(1, 2), nullptr, 16);
  const int g = std::stoi(hex.substr(3, 2), nullptr, 16);
  const int b = std::stoi(hex.substr(5, 2), nullptr, 16);
  int n = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b& p = image.at<cv::Vec3b>(y, x);
      n += std::abs(p[0] - b) <= tolerance && std::abs(p[1] - g) <= tolerance &&
           std::abs(p[2] - r) <= tolerance;
    }
  }
  return n;
}

class ReportToolTest : public TempDirTest {
 protected:
  ReportToolTest() : TempDirTest("slamdb_report_test_") {}

  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  // slamdb_run --sequential on `seq` into NAME.db with NAME.json, with or
  // without recovery; false (with a test failure) if it failed.
  bool Run(const std::string& seq, const std::string& name, bool recovery,
           const std::string& extra = "") const {
    const CommandResult r =
        Tool("slamdb_run", "--dataset " + seq + " --db " + Path(name + ".db") + " --gt " + seq +
                               "/groundtruth.txt --sequential --summary-json " +
                               Path(name + ".json") + (recovery ? "" : " --no-recovery") +
                               extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return r.exit_code == 0;
  }

  bool Perturb(const std::string& in, const std::string& out, const std::string& args) const {
    const CommandResult r = Tool("slamdb_perturb", "--in " + in + " --out " + out + " " + args);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return r.exit_code == 0;
  }

  // Checks that the figures of run `k` of `html` are slamdb_eval's for
  // NAME.db and slamdb_run's summary NAME.json.
  void ExpectFiguresOfEvalAndRun(const std::string& html, size_t k, const std::string& name,
                                 const std::string& gt) const {
    const std::string figures = ReportFigures(html, k);
    ASSERT_FALSE(figures.empty());
    const CommandResult eval =
        Tool("slamdb_eval", "--gt " + gt + " --db " + Path(name + ".db") + " --json");
    ASSERT_EQ(eval.exit_code, 0) << eval.output;
    for (const char* key : {"frames", "tracked", "recovered", "online_tcr", "overall_tcr",
                            "matched", "ate_rmse_m", "ate_tracked_rmse_m", "ate_recovered_rmse_m",
                            "rpe_trans_rmse_m", "rpe_rot_rmse_deg", "scale", "global_scale",
                            "window_scale_min", "window_scale_max", "window_scale_ratio",
                            "stretches", "displacement_rmse_m", "short_stretch_share"}) {
      // Both written by JsonWriter: equal text is equal doubles.
      EXPECT_EQ(JsonToken(figures, key), JsonToken(eval.output, key)) << name << " " << key;
    }
    const std::string summary = ReadFileToString(Path(name + ".json"));
    for (const char* key : {"maps", "keyframes", "map_points", "mean_track_ms"}) {
      EXPECT_EQ(JsonToken(figures, key), JsonToken(summary, key)) << name << " " << key;
    }
    // The runtime's mean recover time sums the same values in another order.
    if (JsonToken(figures, "recover_frames") == JsonToken(summary, "recovery_frames") &&
        JsonToken(figures, "mean_recover_ms") != "null") {
      EXPECT_NEAR(std::stod(JsonToken(figures, "mean_recover_ms")),
                  std::stod(JsonToken(summary, "mean_recover_ms")), 1e-9)
          << name;
    }
    // The visible table shows them (4 decimals for TCR and ATE).
    char cell[64];
    std::snprintf(cell, sizeof(cell), ">%.4f<", std::stod(JsonToken(eval.output, "online_tcr")));
    EXPECT_NE(html.find(std::string("data-key=\"online_tcr\" data-value=\"") +
                        JsonToken(eval.output, "online_tcr") + "\"" + cell),
              std::string::npos)
        << name << " " << cell;
  }

  // Headless Chromium on `html_path`: every console message (the page
  // prints none, so any is an error), the screenshot and the DOM after the
  // scripts ran.
  struct Page {
    std::vector<std::string> console;
    cv::Mat screenshot;
    std::string dom;
  };
  Page Load(const std::string& html_path, int width, int height) const {
    Page page;
    const std::string png = Path("screenshot.png");
    const std::string log = Path("chromium.log");
    // One run: the DOM on stdout, the log (console messages) on stderr, and
    // the screenshot of the window.
    const CommandResult r = RunCommand(
        "timeout 120 " + kChromium +
        " --headless --no-sandbox --disable-gpu --no-first-run --user-data-dir=" +
        Path("chromium-profile") + " --enable-logging=stderr --v=0 --dump-dom --screenshot=" +
        png + " --window-size=" + std::to_string(width) + "," + std::to_string(height) +
        " file://" + fs::absolute(html_path).string() + " 2>" + log);
    EXPECT_EQ(r.exit_code, 0) << ReadFileToString(log);
    page.dom = r.output;
    std::istringstream lines(ReadFileToString(log));
    std::string line;
    while (std::getline(lines, line)) {
      if (line.find(":CONSOLE") != std::string::npos) page.console.push_back(line);
    }
    page.screenshot = cv::imread(png, cv::IMREAD_COLOR);
    fs::remove(png);
    fs::remove(log);
    return page;
  }

  // The console check can fail: a page with an error is caught.
  void ExpectConsoleErrorsAreCaught() const {
    const std::string bad = Path("bad.html");
    std::ofstream(bad) << "<!DOCTYPE html><html><body><script>undefined_function();"
                          "</script></body></html>\n";
    const Page page = Load(bad, 200, 100);
    EXPECT_FALSE(page.console.empty()) << "chromium's console log is not read";
    fs::remove(bad);
  }

};

// The shipped sample with 30 frames of pure rotation in front: without
// recovery they stay lost, with recovery they come back.
TEST_F(ReportToolTest, ABReportOfARotatedSampleHasEvalsFiguresAndRendersInChromium) {
  const std::string seq = Path("rot");
  // 30 rotated frames and the first 60 of the sample: 90 frames.
  ASSERT_TRUE(Perturb(kSample, seq, "--spec rotation:0:30:10 --frames 60"));
  ASSERT_TRUE(Run(seq, "with", true));
  ASSERT_TRUE(Run(seq, "without", false));
  const std::string gt = seq + "/groundtruth.txt";
  const std::string out = Path("report.html");
  const CommandResult r = Tool("slamdb_report", "--db " + Path("with.db") + " --db " +
                                                    Path("without.db") + " --gt " + gt +
                                                    " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  const std::string html = ReadFileToString(out);
  ExpectFiguresOfEvalAndRun(html, 0, "with", gt);
  ExpectFiguresOfEvalAndRun(html, 1, "without", gt);
  const int recovered = std::stoi(JsonToken(ReportFigures(html, 0), "recovered"));
  const int lost_without = std::stoi(JsonToken(ReportFigures(html, 1), "untracked"));
  EXPECT_GE(recovered, 25);  // Most of the 30 rotated frames and those before init.
  EXPECT_GE(lost_without, 25);
  EXPECT_EQ(JsonToken(ReportFigures(html, 1), "recovered"), "0");

  // Deterministic: the same inputs give the same bytes.
  ASSERT_EQ(Tool("slamdb_report", "--db " + Path("with.db") + " --db " + Path("without.db") +
                                      " --gt " + gt + " --out " + Path("again.html"))
                .exit_code,
            0);
  EXPECT_EQ(ReadFileToString(Path("again.html")), html);
  // Without ground truth: no accuracy figures, still every frame.
  const CommandResult no_gt =
      Tool("slamdb_report", "--db " + Path("with.db") + " --out " + Path("no_gt.html"));
  ASSERT_EQ(no_gt.exit_code, 0) << no_gt.output;
  const std::string no_gt_html = ReadFileToString(Path("no_gt.html"));
  EXPECT_EQ(JsonToken(ReportFigures(no_gt_html, 0), "ate_rmse_m"), "null");
  // 90 frames: fewer than 2 windows of 100 poses, said in one line; no
  // scale section at all without ground truth.
  EXPECT_EQ(Occurrences(html, "<p class=\"note ws-none\">"), 2u);
  EXPECT_EQ(no_gt_html.find("Scale over time"), std::string::npos);
  EXPECT_EQ(JsonToken(ReportFigures(no_gt_html, 0), "frames"),
            JsonToken(ReportFigures(html, 0), "frames"));

  if (!HaveChromium()) GTEST_SKIP() << "chromium not installed; the page was not rendered";
  ExpectConsoleErrorsAreCaught();
  // A frame recovery brought back, for the tooltips.
  const std::vector<std::string> a = FrameStatuses(html, 0), b = FrameStatuses(html, 1);
  ASSERT_EQ(a.size(), b.size());
  int probe = -1;
  for (size_t i = 0; i < a.size() && probe < 0; ++i) {
    if (a[i] == "recovered" && b[i] == "lost") probe = static_cast<int>(i);
  }
  ASSERT_GE(probe, 0);
  std::string probed = html;
  probed.insert(probed.rfind("</body>"), TooltipProbe(probe) + View3dProbe());
  std::ofstream(Path("probed.html")) << probed;
  const Page page = Load(Path("probed.html"), 1280, 1400);
  EXPECT_TRUE(page.console.empty()) << page.console.front();
  EXPECT_NE(page.dom.find("id=\"slamdb-report-data\""), std::string::npos);
  // The tooltips name the frame and its status in each run.
  const std::string frame = "frame " + std::to_string(probe) + ": ";
  EXPECT_NE(page.dom.find("data-overview-tip=\"A: with.db: " + frame + "recovered"),
            std::string::npos);
  EXPECT_NE(page.dom.find("B: without.db: " + frame + "lost"), std::string::npos);
  EXPECT_NE(page.dom.find("data-timeline-tip=\"A: with.db: " + frame + "recovered"),
            std::string::npos);
  EXPECT_NE(page.dom.find("data-marker-tip=\"A: with.db: " + frame + "recovered"),
            std::string::npos);
  // The DOM after the scripts ran: overview, 2 runs x (2 plots + timeline).
  EXPECT_EQ(Occurrences(page.dom, "<svg "), 7u);
  // One marker per frame and view; every frame of the sample has ground truth.
  EXPECT_EQ(Occurrences(page.dom, "<circle class=\"pt st-recovered"), 2u * recovered);
  EXPECT_EQ(Occurrences(page.dom, "<circle class=\"pt st-lost"), 2u * lost_without);
  const int frames = std::stoi(JsonToken(ReportFigures(html, 0), "frames"));
  EXPECT_EQ(Occurrences(page.dom, "<circle class=\"pt "), 2u * 2u * frames);
  // The screenshot (the top of the page: summary, frame status, run A's
  // plots): the status bands of both runs (26 px high, 990 px for all
  // frames) are drawn in the status colours, plus markers and bars.
  ASSERT_FALSE(page.screenshot.empty());
  EXPECT_EQ(page.screenshot.cols, 1280);
  const auto band_pixels = [frames](int a_frames, int b_frames) {
    return 26 * 990 * (a_frames + b_frames) / frames;
  };
  const auto figure = [&html](size_t k, const char* key) {
    return std::stoi(JsonToken(ReportFigures(html, k), key));
  };
  const int tracked_px = CountColor(page.screenshot, StatusColor(FrameStatus::kTracked));
  const int recovered_px = CountColor(page.screenshot, StatusColor(FrameStatus::kRecovered));
  const int lost_px = CountColor(page.screenshot, StatusColor(FrameStatus::kLost));
  EXPECT_GT(tracked_px, band_pixels(figure(0, "tracked"), figure(1, "tracked")) * 9 / 10);
  EXPECT_GT(recovered_px, band_pixels(recovered, 0) * 9 / 10);
  EXPECT_GT(lost_px, band_pixels(0, lost_without) * 9 / 10);
  std::cout << "screenshot pixels: tracked " << tracked_px << ", recovered " << recovered_px
            << ", lost " << lost_px << "\n";

  // The 3-D views: every frame's camera (all have ground truth) in view on
  // load, the points drawn, each status present in its colour and the
  // absent ones not; a drag turns the view and redraws it, the wheel zooms
  // out (the distance grows).
  for (int k = 0; k < 2; ++k) {
    const std::string tag = CanvasTag(page.dom, k);
    ASSERT_FALSE(tag.empty()) << k;
    const int shown = NoteAttribute(html, k, "data-points-shown");
    const int first_points = IntAttribute(tag, "data-first-points");
    std::cout << "3-D view " << k << ": " << tag << " of " << shown << " points shown\n";
    EXPECT_EQ(IntAttribute(tag, "data-first-cameras"), frames) << tag;
    EXPECT_EQ(NoteAttribute(html, k, "data-cameras"), frames);
    EXPECT_GT(shown, 100) << k;
    // The first view fits the cameras and the points' 10%-90% box; most
    // points are in it (measured 2026-12-22: 99.9% on the sample, 92% on
    // the vamr_desk prefix below).
    EXPECT_GE(first_points, shown * 3 / 4) << tag;
    EXPECT_GE(IntAttribute(tag, "data-px-points"), first_points) << tag;
    EXPECT_GT(IntAttribute(tag, "data-px-tracked"), 0) << tag;
    EXPECT_EQ(IntAttribute(tag, "data-px-unrecoverable"), 0) << tag;
    if (k == 0) {
      EXPECT_GT(IntAttribute(tag, "data-px-recovered"), 0) << tag;
    } else {
      EXPECT_EQ(IntAttribute(tag, "data-px-recovered"), 0) << tag;
      EXPECT_GT(IntAttribute(tag, "data-px-lost"), 0) << tag;
    }
    EXPECT_EQ(Attribute(tag, "data-drag"), "view redrawn") << tag;
    std::istringstream views(Attribute(tag, "data-views"));
    double yaw0, pitch0, dist0, yaw1, pitch1, dist1, yaw2, pitch2, dist2;
    std::string bar;
    views >> yaw0 >> pitch0 >> dist0 >> bar >> yaw1 >> pitch1 >> dist1 >> bar >> yaw2 >> pitch2 >>
        dist2;
    ASSERT_FALSE(views.fail()) << tag;
    EXPECT_NE(yaw1, yaw0) << tag;
    EXPECT_EQ(dist1, dist0) << tag;
    EXPECT_GT(dist2, dist1 * 1.2) << tag;
  }
}

// A perturbed real sequence: the first 120 frames of vamr_desk with 20 frames
// 97% occluded from frame 60 (the first map is made at frame 39; the tracker
// loses it at the occlusion and makes a second map after it). The figures
// equal slamdb_eval's and slamdb_run's, and the losses and recovered frames
// are drawn.
TEST_F(ReportToolTest, ABReportOfAnOccludedRealSequence) {
  const std::string real = kShared + "/vamr_desk";
  if (!fs::exists(real + "/rgb.txt")) GTEST_SKIP() << real << " not found";
  const std::string seq = Path("occluded");
  ASSERT_TRUE(Perturb(real, seq, "--spec occlusion:60:20:0.97 --frames 120"));
  ASSERT_TRUE(Run(seq, "with", true));
  ASSERT_TRUE(Run(seq, "without", false));
  const std::string gt = seq + "/groundtruth.txt";
  const std::string out = Path("report.html");
  const CommandResult r = Tool("slamdb_report", "--db " + Path("with.db") + " --db " +
                                                    Path("without.db") + " --gt " + gt +
                                                    " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  const std::string html = ReadFileToString(out);
  ExpectFiguresOfEvalAndRun(html, 0, "with", gt);
  ExpectFiguresOfEvalAndRun(html, 1, "without", gt);
  const auto figure = [&html](size_t k, const char* key) {
    return std::stoi(JsonToken(ReportFigures(html, k), key));
  };
  const int frames = figure(0, "frames");
  EXPECT_GT(figure(1, "untracked"), 0);
  EXPECT_GT(figure(0, "recovered"), 0);
  // Every stretch the tracker lost is listed, with what ended it.
  EXPECT_EQ(Occurrences(html, "<table class=\"list stretches\">"), 2u);
  EXPECT_GE(Occurrences(html, "at frame "), 2u);

  if (!HaveChromium()) GTEST_SKIP() << "chromium not installed; the page was not rendered";
  const Page page = Load(out, 1280, 1400);
  EXPECT_TRUE(page.console.empty()) << page.console.front();
  EXPECT_EQ(Occurrences(page.dom, "<svg "), 7u);
  EXPECT_GE(Occurrences(page.dom, "<circle class=\"pt st-recovered"), 1u);
  // The 3-D views on real points: drawn, every camera in view on load.
  for (int k = 0; k < 2; ++k) {
    const std::string tag = CanvasTag(page.dom, k);
    const int shown = NoteAttribute(html, k, "data-points-shown");
    std::cout << "3-D view " << k << ": " << tag << " of " << shown << " points shown, "
              << NoteAttribute(html, k, "data-points-drawable") << " drawable, "
              << NoteAttribute(html, k, "data-points") << " not culled\n";
    EXPECT_EQ(IntAttribute(tag, "data-drawn-cameras"), NoteAttribute(html, k, "data-cameras"))
        << tag;
    EXPECT_GT(shown, 1000) << k;
    EXPECT_GE(IntAttribute(tag, "data-drawn-points"), shown * 3 / 4) << tag;
  }
  ASSERT_FALSE(page.screenshot.empty());
  // The status bands of both runs, as in the synthetic case.
  const auto band_pixels = [frames](int n) { return 26 * 990 * n / frames; };
  EXPECT_GT(CountColor(page.screenshot, StatusColor(FrameStatus::kLost)),
            band_pixels(figure(1, "untracked")) * 9 / 10);
  EXPECT_GT(CountColor(page.screenshot, StatusColor(FrameStatus::kRecovered)),
            band_pixels(figure(0, "recovered")) * 9 / 10);
  EXPECT_GT(CountColor(page.screenshot, StatusColor(FrameStatus::kTracked)),
            band_pixels(figure(0, "tracked") + figure(1, "tracked")) * 9 / 10);
}

TEST_F(ReportToolTest, UserErrorsNameTheFileAndLeaveNoOutput) {
  ASSERT_TRUE(Run(kSample, "run", true, " --max-frames 20"));
  const std::string db = Path("run.db");
  const std::string gt = kSample + "/groundtruth.txt";
  const std::string out = Path("r.html");
  const std::vector<std::string> before = Entries();
  const auto expect_error = [&](const std::string& args, const std::string& message,
                                int code = 1) {
    const CommandResult r = Tool("slamdb_report", args);
    EXPECT_EQ(r.exit_code, code) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    EXPECT_EQ(Entries(), before) << args;
  };
  expect_error("--db " + Path("missing.db") + " --out " + out,
               Path("missing.db") + ": no such file");
  std::ofstream(Path("text.db")) << "not a database at all, just some text\n";
  const std::vector<std::string> with_text = Entries();
  const auto expect_error_keeping = [&](const std::string& args, const std::string& message) {
    const CommandResult r = Tool("slamdb_report", args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
    EXPECT_EQ(Entries(), with_text) << args;
  };
  expect_error_keeping("--db " + Path("text.db") + " --out " + out, Path("text.db") + ": ");
  std::ofstream(Path("bad_gt.txt")) << "1.0 2.0 oops\n";
  const std::vector<std::string> with_gt = Entries();
  {
    const CommandResult r =
        Tool("slamdb_report", "--db " + db + " --gt " + Path("bad_gt.txt") + " --out " + out);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(Path("bad_gt.txt")), std::string::npos) << r.output;
    EXPECT_EQ(Entries(), with_gt);
  }
  {
    const CommandResult r = Tool("slamdb_report", "--db " + db + " --gt " + Path("none.txt") +
                                                      " --out " + out);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(Path("none.txt") + ": no such file"), std::string::npos) << r.output;
  }
  // Unwritable output: its folder does not exist.
  {
    const CommandResult r =
        Tool("slamdb_report", "--db " + db + " --out " + Path("no/such/dir/r.html"));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(Path("no/such/dir/r.html")), std::string::npos) << r.output;
  }
  // The output may not be an input.
  {
    const std::string db_bytes = ReadFileToString(db);
    const CommandResult r = Tool("slamdb_report", "--db " + db + " --out " + db + " --overwrite");
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(db + ": is an input database"), std::string::npos) << r.output;
    EXPECT_EQ(ReadFileToString(db), db_bytes);
  }
  // Usage errors.
  {
    const CommandResult r = Tool("slamdb_report", "--out " + out);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    const CommandResult r2 = Tool("slamdb_report", "--db " + db + " --db " + db + " --gt " + gt +
                                                       " --gt " + gt + " --gt " + gt +
                                                       " --out " + out);
    EXPECT_EQ(r2.exit_code, 2) << r2.output;
    EXPECT_FALSE(fs::exists(out));
  }
  // An existing output is kept unless --overwrite.
  std::ofstream(out) << "old\n";
  {
    const CommandResult r = Tool("slamdb_report", "--db " + db + " --out " + out);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find(out), std::string::npos) << r.output;
    EXPECT_EQ(ReadFileToString(out), "old\n");
  }
  {
    const CommandResult r = Tool("slamdb_report", "--db " + db + " --out " + out + " --overwrite");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(ReadFileToString(out).rfind("<!DOCTYPE html>", 0), 0u);
  }
  // Nothing else was left behind (no temporary names).
  std::vector<std::string> expected = with_gt;
  expected.push_back("r.html");
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(Entries(), expected);
}

}  // namespace
}  // namespace slamdb
