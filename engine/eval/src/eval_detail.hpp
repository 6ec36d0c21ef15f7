#pragma once
// What the replay (evaluation.cpp) and its report (eval_report.cpp) share (internal to eval).

#include <string>

namespace interplay::eval_detail {

inline constexpr double kTimeEps_s = 1e-6;

/// "interactive" and "map-based": the models with route hypotheses (route KL, rollouts).
bool isSceneModel(const std::string& name);

/// A horizon as the key of the report's per-horizon objects ("1", "2.5").
std::string horizonKey(double h);

}  // namespace interplay::eval_detail
