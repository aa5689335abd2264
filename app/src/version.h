// SPDX-License-Identifier: MIT
// The twincal version recorded in journals and results.
#pragma once

namespace twincal::app {

#ifdef TWINCAL_VERSION_STRING
inline constexpr const char* kTwincalVersion = TWINCAL_VERSION_STRING;
#else
inline constexpr const char* kTwincalVersion = "unknown";
#endif

}  // namespace twincal::app
