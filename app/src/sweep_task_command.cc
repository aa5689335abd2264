// SPDX-License-Identifier: MIT
// twincal sweep-task DIR I: runs task I of the sweep plan DIR/sweep_plan.json (what each
// array task of DIR/sweep.sbatch does). A done task exits at once; a task with a journal
// resumes it (`twincal run --resume`); any other starts afresh with the same arguments as
// `twincal sweep` gives its runs. The attempt's end goes to RUN_DIR/task_status.json.
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "journal.h"
#include "run_options.h"
#include "sweep_plan.h"
#include "twincal/kinematics/atomic_file.h"
#include "twincal/kinematics/error.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;

// Runs the request, turning what main() would report into an exit code and a message.
int RunCaught(const RunRequest& request, std::string* message) {
  try {
    return RunScenario(request);
  } catch (const kinematics::ModelError& e) {
    *message = e.what();
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    *message = e.what();
    return kExitBadInput;
  } catch (const std::exception& e) {
    *message = e.what();
    return kExitRuntimeFailure;
  }
}

}  // namespace

CommandRunner RegisterSweepTask(CLI::App* app) {
  struct Options {
    std::string dir;
    int index = -1;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* cmd = app->add_subcommand(
      "sweep-task",
      "Run task I of a `twincal sweep --slurm DIR` plan (what array task I of DIR/sweep.sbatch "
      "does): nothing if done, resume if interrupted, start otherwise");
  cmd->add_option("sweep_dir", opt->dir, "Sweep directory (sweep_plan.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("index", opt->index, "Task index, 0-based (SLURM_ARRAY_TASK_ID)")
      ->required()
      ->check(IntegerIn(0, std::numeric_limits<int>::max()));
  return [opt]() {
    const SweepPlan plan = SweepPlan::Load(opt->dir);
    const std::vector<SweepTask> tasks = plan.Tasks();
    if (opt->index >= static_cast<int>(tasks.size()))
      throw std::invalid_argument("index: " + std::to_string(opt->index) + " is past the plan's " +
                                  std::to_string(tasks.size()) + " tasks (0.." +
                                  std::to_string(tasks.size() - 1) + ")");
    const SweepTask& task = tasks[opt->index];
    const std::string what = "task " + std::to_string(opt->index) + " (" + task.strategy +
                             ", seed " + std::to_string(task.seed) + ", " + task.dir + ")";
    const TaskState state = InspectTask(task);
    if (state.kind == TaskState::kDone) {
      std::cout << what << ": already done, nothing to do\n";
      return kExitOk;
    }
    const fs::path status_file = fs::path(task.dir) / kTaskStatusFile;
    fs::remove(status_file);  // this attempt's end replaces the last one's
    RunRequest request;
    if (fs::exists(fs::path(task.dir) / Journal::kFileName)) {
      std::cout << what << ": resuming (" << state.detail << ")" << std::endl;
      request.resume = task.dir;
      request.quiet = true;
      request.no_plots = true;
    } else {
      std::cout << what << ": starting" << std::endl;
      fs::create_directories(task.dir);
      request = plan.FreshRun(task);
    }
    std::string message;
    const int code = RunCaught(request, &message);
    const nlohmann::json status = {{"exit_code", code}, {"message", message}};
    kinematics::WriteFileAtomically(status_file.string(), status.dump(2) + "\n");
    if (code == kExitOk) {
      std::cout << what << ": done\n";
    } else {
      std::cerr << "twincal sweep-task: " << what << ": exit code " << code << ": " << message
                << "\n";
    }
    return code;
  };
}

}  // namespace twincal::app
