#pragma once
/// \file progress.hpp
/// Progress and cancellation hook passed into long operations (like OpenVDB's interrupter).
/// Library code only calls it; tools/ decides whether and how to show it.

#include <functional>
#include <string_view>

namespace vgrade {

/// Called with the stage name and the fraction done in [0, 1]. Returns false to cancel.
/// May be called from worker threads; implementations must be thread-safe.
using ProgressFn = std::function<bool(std::string_view stage, double fraction)>;

/// Calls `fn` if set; true means "go on".
inline bool report_progress(const ProgressFn& fn, std::string_view stage, double fraction) {
  return !fn || fn(stage, fraction);
}

}  // namespace vgrade
