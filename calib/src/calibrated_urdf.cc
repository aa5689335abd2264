// SPDX-License-Identifier: MIT
#include "twincal/calib/calibrated_urdf.h"

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "twincal/calib/physical_model.h"
#include "twincal/kinematics/robot_io.h"

namespace twincal::calib {

using kinematics::RobotModel;

std::string ExportCalibratedUrdf(const RobotModel& calibrated) {
  return kinematics::ExportUrdf(calibrated);
}

std::string ExportCalibratedUrdf(const RobotModel& calibrated, const std::string& comment) {
  std::string urdf = ExportCalibratedUrdf(calibrated);
  if (comment.empty()) return urdf;
  std::string safe = comment;  // "--" may not appear inside an XML comment
  for (size_t k; (k = safe.find("--")) != std::string::npos;) safe.replace(k, 2, "- ");
  const size_t at =
      urdf.rfind("?>", urdf.find('\n')) != std::string::npos ? urdf.find('\n') + 1 : 0;
  urdf.insert(at, "<!-- " + safe + " -->\n");
  return urdf;
}

std::string UncarriedTerms(const NonlinearCalibrationResult& e) {
  if (e.physics.size() == 0 || e.physics.isZero(0)) return "";
  std::ostringstream os;
  os << "twincal: this URDF carries the calibrated geometry only; the calibration also "
        "estimated physical terms a URDF cannot carry (the model file has them):";
  const std::vector<std::string> names = PhysicalParameterNames(e.nominal);
  for (Eigen::Index i = 0; i < e.physics.size(); ++i) {
    if (e.physics[i] != 0.0) os << " " << names[i] << "=" << e.physics[i];
  }
  os << " (SI units: rad/(N m), kg, kg m, rad)";
  return os.str();
}

void WriteCalibratedUrdf(const RobotModel& calibrated, const std::string& path) {
  std::ofstream out(path);
  out << ExportCalibratedUrdf(calibrated);
  out.close();
  if (!out) throw std::runtime_error("WriteCalibratedUrdf: cannot write '" + path + "'");
}

}  // namespace twincal::calib
