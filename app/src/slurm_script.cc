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

void CheckSlurmTime(const std::string& time) {
  static const std::regex kForm(
      R"(^(?:(\d+)-(\d+)(?::(\d+)(?::(\d+))?)?|(\d+)(?::(\d+)(?::(\d+))?)?)$)");
  std::smatch m;
  const std::string forms =
      " (expected minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS, e.g. 30 or 2:00:00)";
  if (time.size() > 32 || !std::regex_match(time, m, kForm))
    throw std::invalid_argument("--time: '" + time + "' is not a Slurm time limit" + forms);
  auto num = [&](int i) { return m[i].matched ? std::stoll(m[i].str()) : 0LL; };
  long long total = 0;  // seconds
  if (m[1].matched) {
    const long long d = num(1), h = num(2), mi = num(3), s = num(4);
    if (h >= 24 || mi >= 60 || s >= 60)
      throw std::invalid_argument("--time: '" + time + "': hours must be below 24 and minutes " +
                                  "and seconds below 60 after a day count" + forms);
    total = ((d * 24 + h) * 60 + mi) * 60 + s;
  } else if (m[7].matched) {  // HH:MM:SS
    if (num(6) >= 60 || num(7) >= 60)
      throw std::invalid_argument("--time: '" + time + "': minutes and seconds must be below 60" +
                                  forms);
    total = (num(5) * 60 + num(6)) * 60 + num(7);
  } else {  // MM or MM:SS
    if (m[6].matched && num(6) >= 60)
      throw std::invalid_argument("--time: '" + time + "': seconds must be below 60" + forms);
    total = num(5) * 60 + num(6);
  }
  if (total <= 0) throw std::invalid_argument("--time: '" + time + "' is zero" + forms);
}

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
