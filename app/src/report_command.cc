// SPDX-License-Identifier: MIT
// twincal report: summarise a run (or sweep) directory, draw its plots and its HTML page.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "report_html.h"
#include "results.h"

namespace twincal::app {

CommandRunner RegisterReport(CLI::App* app) {
  struct Options {
    std::string dir;
    bool no_plots = false;
    bool html = false;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "report",
      "Print the final metrics of a run or sweep directory and draw its PNG plots "
      "(scripts/plot_results.py, python3-matplotlib)");
  cmd->add_option("run_dir", opt->dir,
                  "Run directory (results.json) or sweep directory "
                  "(sweep.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_flag("--no-plots", opt->no_plots, "Do not draw the PNG plots");
  cmd->add_flag("--html", opt->html,
                "Also write DIR/report.html: the arm in 3D at each measurement, the hold-out "
                "errors and the curves, one self-contained page (docs/report.md)");
  return [opt]() {
    namespace fs = std::filesystem;
    const fs::path dir(opt->dir);
    const bool sweep = fs::exists(dir / "sweep.json");
    const fs::path file = dir / (sweep ? "sweep.json" : "results.json");
    std::ifstream in(file);
    if (!in) throw std::invalid_argument(opt->dir + ": no results.json or sweep.json here");
    nlohmann::json j;
    try {
      in >> j;
    } catch (const nlohmann::json::exception& e) {
      throw std::invalid_argument(file.string() + ": not valid JSON: " + e.what());
    }
    if (sweep) {
      std::cout << "sweep of " << j.value("scenario", "?") << " over " << j["seeds"].size()
                << " seeds\n";
      for (const auto& [name, st] : j["strategies"].items()) {
        std::printf("  %-10s final position RMS mean %.6g mm, median %.6g mm (%d runs ok)\n",
                    name.c_str(), st.value("final_position_rms_mean", 0.0) * 1e3,
                    st.value("final_position_rms_median", 0.0) * 1e3, st.value("runs_ok", 0));
      }
    } else {
      const auto& fin = j["final"];
      const auto& ini = j["initial"];
      std::printf("%s (%s, %s): %d measurements, %s\n", j["scenario"].value("name", "?").c_str(),
                  j["scenario"].value("strategy", "?").c_str(),
                  j["scenario"].value("model", "?").c_str(), fin.value("num_measurements", 0),
                  j.value("stop_reason", "").c_str());
      std::printf("  position RMS %.6g mm -> %.6g mm (max %.6g mm)\n",
                  ini.value("position_rms", 0.0) * 1e3, fin.value("position_rms", 0.0) * 1e3,
                  fin.value("position_max", 0.0) * 1e3);
      std::printf("  rotation RMS %.6g mrad -> %.6g mrad\n", ini.value("rotation_rms", 0.0) * 1e3,
                  fin.value("rotation_rms", 0.0) * 1e3);
      std::printf("  paper norm %.6g, run time %.3g s\n", fin.value("paper_norm", 0.0),
                  j["timings"].value("total_seconds", 0.0));
    }
    if (opt->html) std::cout << "  report: " << WriteHtmlReport(opt->dir) << "\n";
    if (opt->no_plots) return kExitOk;
    std::string msg;
    if (!DrawPlots(opt->dir, &msg)) {
      std::cerr << "twincal report: plots failed: " << msg << "\n";
      return kExitRuntimeFailure;
    }
    std::cout << "  plots: " << opt->dir << "/*.png\n";
    return kExitOk;
  };
}

}  // namespace twincal::app
