// SPDX-License-Identifier: MIT
// The HTML run report: DIR/report.html, one self-contained page (no server, no network) with
// the robot in 3D, the measurements, the hold-out errors, the curves and the run's summary.
//
// The page is the template built from web/ (web/build.mjs: web/src/report.js bundled with
// three.js, urdf-loader and plotly.js from web/node_modules, installed by scripts/setup.sh
// with `npm ci`) with the run's data inlined as JSON in <script id="twincal-data">:
//   {title, run: {label, results (results.json without the scenario text),
//                 robot: {name, urdf, joints: [movable joint names], links: [link names],
//                         meshes: {KEY: {format: "stl"|"dae"|..., base64}}},
//                 measurements: {q: [[rad or m]], p_base: [[m]]},
//                 test: {p_base: [[m]], position_error: [m]},
//                 line: {s: [m], position_error: [m]},
//                 environment: {ground_height: m or null, keep_out: [{min, max}]}},
//    sweep: null or {seeds, strategies: [{name, runs_ok, mean, median}],
//                    curve: [{strategy, seed, n, position_rms}]}}
// All positions in the robot base frame (m). The robot is kinematics::ExportUrdf of the
// scenario's robot (a DH robot too), its mesh file names (package:// resolved the way the
// run resolved them) replaced by keys of `meshes`. Measured positions are the journaled
// X_meas_tool moved into the base frame with the scenario's X_meas_base; test positions
// are the nominal FK at the hold-out q of errors.csv.
#pragma once

#include <string>

namespace twincal::app {

/// The page template (HTML with the script inlined): $TWINCAL_REPORT_TEMPLATE if set, else
/// the one the build made (TWINCAL_REPORT_TEMPLATE_BUILT, BUILD/web/report-template.html).
/// Returns "" when neither exists.
std::string ReportTemplatePath();

/// Writes DIR/report.html for a run directory (results.json, journal.sqlite, errors.csv,
/// line.csv) or a sweep directory (sweep.json, sweep_curve.csv, the runs under it; the 3D
/// view shows the first strategy's first successful run). Returns the page's path.
/// Throws std::invalid_argument naming the file and field on bad or missing input,
/// std::runtime_error when the template is missing or the page cannot be written.
std::string WriteHtmlReport(const std::string& dir);

/// WriteHtmlReport for the end of `run` and `sweep`: true and *message = the page's path,
/// or false and *message = why there is no page (the run itself is not failed by it).
bool TryWriteHtmlReport(const std::string& dir, std::string* message);

}  // namespace twincal::app
