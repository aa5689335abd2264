// SPDX-License-Identifier: MIT
#include "slurm_script.h"

#include <cctype>
#include <filesystem>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "twincal/kinematics/atomic_file.h"

namespace twincal::app {
namespace {

namespace fs = std::filesystem;

// Single-quoted for bash: ' becomes '\''.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// The scenario name with anything but letters, digits, '.', '_' and '-' replaced by '_'.
std::string JobName(std::string name) {
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  return name.substr(0, 64);
}

}  // namespace

void CheckSlurmMem(const std::string& mem) {
  static const std::regex kForm(R"(^([0-9]{1,12})([KMGT]?)$)");
  std::smatch m;
  if (!std::regex_match(mem, m, kForm) || std::stoll(m[1].str()) == 0)
    throw std::invalid_argument("--mem: '" + mem +
                                "' is not a Slurm memory size (expected a positive integer with "
                                "an optional unit K, M, G or T, e.g. 500M or 4G)");
}

std::string SlurmScript(const SweepPlan& plan, const SlurmOptions& o, const std::string& twincal) {
  const std::string out = fs::absolute(plan.out).lexically_normal().string();
  const size_t n = plan.Tasks().size();
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# twincal sweep of " << plan.scenario_name << " on Slurm: " << n
    << " array tasks, one per (strategy, seed) of sweep_plan.json.\n"
    << "# Submit: sbatch " << out << "/sweep.sbatch\n"
    << "# Then:   twincal report " << out << "   (aggregates, lists unfinished tasks)\n"
    << "# Re-submitting runs again only the tasks that did not finish: a done task exits at\n"
    << "# once, an interrupted one resumes from its journal. sbatch flags override the\n"
    << "# lines below, e.g. sbatch --time=4:00:00 --array=3,5 -p PARTITION ...\n"
    << "#SBATCH --job-name=twincal-sweep-" << JobName(plan.scenario_name) << "\n"
    << "#SBATCH --array=0-" << n - 1;
  if (o.max_running > 0) s << "%" << o.max_running;
  s << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=1\n"
    << "#SBATCH --time=" << o.time << "\n"
    << "#SBATCH --mem=" << o.mem << "\n"
    << "#SBATCH --output=" << out << "/slurm-logs/%A_%a.out\n"
    << "set -euo pipefail\n"
    << "exec " << Quote(twincal) << " sweep-task " << Quote(out)
    << " \"${SLURM_ARRAY_TASK_ID:?not running as a Slurm array task}\"\n";
  return s.str();
}

std::string WriteSlurmScript(const SweepPlan& plan, const SlurmOptions& o,
                             const std::string& twincal) {
  const fs::path dir(plan.out);
  fs::create_directories(dir / "slurm-logs");
  const fs::path script = dir / "sweep.sbatch";
  kinematics::WriteFileAtomically(script.string(), SlurmScript(plan, o, twincal));
  fs::permissions(script, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec,
                  fs::perm_options::add);
  return script.string();
}

}  // namespace twincal::app
