// SPDX-License-Identifier: MIT
// Parsing joint configurations from the command line or standard input.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "twincal/kinematics/robot_model.h"

namespace twincal::app {

/// Splits "a:b:c" into folders (empty items dropped).
std::vector<std::string> SplitPath(const std::string& colon_separated);

/// Parses "q1 q2 ..." (spaces or commas) into exactly model.num_joints() finite values
/// inside the joint limits. Throws kinematics::ModelError naming `source` (and the line,
/// when > 0) otherwise.
Eigen::VectorXd ParseConfiguration(const std::string& text, const kinematics::RobotModel& model,
                                   const std::string& source, int line);

/// Reads the configurations of a file, one per non-empty line (# lines skipped), each
/// "q1 q2 ..." or a JSON object with the joint values in "q" (twincal ask / tell lines).
void ReadConfigurations(const std::string& path, const kinematics::RobotModel& model,
                        std::vector<Eigen::VectorXd>* out);

/// Calls `fn` with each configuration: the one in `arg`, or, when `arg` is "-", one per
/// non-empty line of standard input (lines starting with # skipped; a line starting with {
/// is a JSON object with the joint values in "q", as twincal ask prints them). Output already made for
/// earlier lines stands when a later line is bad. Returns the exit code.
int ForEachConfiguration(const std::string& arg, const kinematics::RobotModel& model,
                         const std::string& flag,
                         const std::function<void(const Eigen::VectorXd&)>& fn);

/// As ForEachConfiguration, but `fn` gets the configurations in batches of at most
/// `max_batch` (>= 1), for callers whose work per call is cheaper per configuration when
/// batched (a GP prediction). From standard input a batch ends when no further line is
/// waiting, so an interactive caller (one line, then wait for its answer) still gets each
/// answer at once; a file or pipe that is ahead is taken in batches. The configurations
/// before a bad line are handed to `fn` before the error is thrown.
int ForEachConfigurationBatch(
    const std::string& arg, const kinematics::RobotModel& model, const std::string& flag,
    int max_batch, const std::function<void(const std::vector<Eigen::VectorXd>&)>& fn);

}  // namespace twincal::app
