#pragma once
// Writing intentions and predictions: JSON (schema in docs/output.md) and the INTERPRET challenge
// submission CSV layout, so results can be compared with the published leaderboards.

#include "interplay/filter/scene_filter.hpp"
#include "interplay/predict/prediction.hpp"

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace interplay {

/// Intentions of time t_s as one JSON object (docs/output.md, "intentions").
std::string intentionsToJson(double t_s, const std::vector<AgentIntention>& intentions,
                             const std::vector<Combination>& combinations, int indent = 2);

/// A prediction as one JSON object (docs/output.md, "prediction").
std::string predictionToJson(const ScenePrediction& prediction, int indent = 2);

/// Where a prediction sits in an INTERPRET case: the frame id and timestamp of t0 and the frame
/// period of the output rows.
struct InterpretCase {
  std::int64_t case_id = 1;
  std::int64_t frame_id_t0 = 0;
  std::int64_t timestamp_ms_t0 = 0;
  double frame_period_s = 0.1;  ///< INTERACTION is recorded at 10 Hz
  std::size_t frames = 30;      ///< rows per agent: 3 s at 10 Hz
};

/// The header line "case_id,track_id,frame_id,timestamp_ms,x1,y1,...,x6,y6".
std::string interpretCsvHeader();

/// One row per agent and future frame k = 1..frames: the positions of the agent's six most
/// probable modes at t0 + k * frame_period (interpolated; frames before the first predicted step
/// extend the first segment backwards; an agent with fewer than six modes repeats its most
/// probable one). Throws InputError when the frames reach beyond the horizon.
void writeInterpretCsv(std::ostream& out, const ScenePrediction& prediction, const InterpretCase& c);

}  // namespace interplay
