// SPDX-License-Identifier: MIT
// Output files written whole or not at all: every file twincal writes (results.json,
// curve.csv, model.yaml, corrected.urdf, sweep.json, ...) goes through WriteFileAtomically.
#pragma once

#include <string>

namespace twincal::kinematics {

/// Writes `contents` to `path` atomically: to a temporary "PATH.tmp-PID" in the same folder,
/// flushed and fsynced, then renamed over `path` (and the folder fsynced). A reader, a kill
/// or a full disk sees the previous file or the new one, never a truncated one; on failure
/// the temporary is removed and std::runtime_error names `path` and the reason.
void WriteFileAtomically(const std::string& path, const std::string& contents);

}  // namespace twincal::kinematics
