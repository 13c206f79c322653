// The slamdb_report page: one self-contained HTML file (inline CSS, inline SVG
// and small inline scripts for the tooltips and the 3-D view; no network, no
// external resource) showing one or more runs (report/report_model.h):
//
// - the summary table, one column per run (the recovery paper's Table 2:
//   online / overall TCR, RMS ATE, RMS RPE, maps, keyframes, map points,
//   mean track and recover time, and a few more: the maps at the end and
//   the merges, "map A -> B at frame N (scale s)");
// - the frame status of every run on one frame axis (where the losses were,
//   which frames recovery brought back);
// - per run: top and side view of the trajectory (the estimate after its
//   per-map alignment against the ground truth, each frame a marker in its
//   status colour; frames without an aligned pose are hollow markers at their
//   ground-truth position), the per-frame timeline (events, status, the
//   tracker's reason, map, keyframes, matched map points, map points, track
//   and recover time), the loss stretches, the maps and the events. Loops
//   (at the loop event's frame) and merges (at the merged map's keyframe,
//   map_merges.frame_id) are marked on both trajectory views and in the
//   timeline's events lane (class "mk mk-loop" / "mk mk-merge");
// - per run with ground truth: the window scale over time (<svg
//   class="winscale">, the timeline's frame axis): each window of the
//   scale-consistency evaluation as a segment (class "ws", "ws ws-out"
//   outside 1/1.5..1.5; data-first, data-last, data-scale, data-rel) at its
//   Sim(3) scale over the global one, on a log axis (data-ylo, data-yhi)
//   with a dashed line at 1 ("ws-one") and the bounds ("ws-bound"); fewer
//   than 2 windows with a scale: one line (class "note ws-none"). The
//   summary table then has the window scale max / min, the displacement
//   error and the short-stretch share (slamdb_eval's keys);
// - per run: a 3-D view (<canvas class="view3d">, drawn by the page's own
//   script with canvas 2-D and its own perspective projection; no WebGL, no
//   library): the map points (ReportRun::cloud, at most kReportViewMaxPoints,
//   the page says how many of how many) and every drawn frame's camera as a
//   small frustum in its status colour (dashed at a ground-truth pose), in
//   the trajectory plots' coordinates, with the ground truth; drag to
//   rotate, shift-drag to pan, wheel to zoom, double-click to reset. The
//   canvas records what it drew (data-drawn-points, data-drawn-cameras) and
//   its view (data-view: yaw, pitch, distance).
//
// Every text from the inputs (paths, details) is HTML-escaped. The output is
// a pure function of the runs and options (no date, no randomness), so equal
// inputs give byte-identical pages. The figures are also embedded as JSON in
// <script type="application/json" id="slamdb-report-data"> (keys as in
// slamdb_eval --json and slamdb_run --summary-json) with per-frame columns,
// each run's "view3d" (points, cameras and ground truth as base64 of
// little-endian float32: x y z per point, x y z qw qx qy qz per frame, NaN
// for frames not drawn) and the page's "colors".
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "report/report_model.h"
#include "scene/types.h"

namespace slamdb {

struct HtmlReportOptions {
  std::string title = "slamdb report";

  bool Check() const { return !title.empty(); }
};

// Precondition: !runs.empty(), options.Check().
std::string RenderHtmlReport(const std::vector<ReportRun>& runs,
                             const HtmlReportOptions& options);

// `text` escaped for HTML text and double- or single-quoted attributes.
std::string HtmlEscape(std::string_view text);

// The colours of the page, "#rrggbb": status fills (markers, bands, bars),
// the tracker's reasons and the event types.
const char* StatusColor(FrameStatus status);
const char* ReasonColor(FailureReason reason);
const char* EventColor(EventType type);

}  // namespace slamdb
