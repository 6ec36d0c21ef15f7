// An evaluation put together from per-file parts (what `interplay eval` does under mpirun): the
// parts, sent as bytes and merged in file order, give exactly evaluate()'s report.
#include "interplay/error.hpp"
#include "interplay/eval/evaluation.hpp"
#include "sim_recording.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <bit>
#include <cmath>
#include <limits>

namespace interplay {
namespace {

EvalOptions partOptions() {
  EvalOptions o;
  o.filter = preset("interaction");
  o.filter.particles = 150;
  o.filter.threads = 1;
  o.models = {"interactive", "lane-cv", "cv"};
  o.breakdown = true;
  return o;
}

// The report as JSON without the runtime figures (wall times differ from run to run).
nlohmann::json withoutRuntime(const EvalReport& r) {
  nlohmann::json j = nlohmann::json::parse(evalReportToJson(r));
  j.erase("runtime");
  return j;
}

void expectSameBits(const MeanStat& a, const MeanStat& b, const std::string& what) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.sum), std::bit_cast<std::uint64_t>(b.sum)) << what;
  EXPECT_EQ(a.n, b.n) << what;
}

TEST(EvalParts, MergedInFileOrderTheyAreEvaluateBitForBit) {
  const test::SimFiles a = test::simulatedRecording("scene1", 3), b = test::simulatedRecording("scene1", 4);
  const test::SimFiles c = test::simulatedRecording("scene1", 5);
  const EvalOptions o = partOptions();
  const std::vector<TrackFile> files{a.file, b.file, c.file};
  const EvalReport whole = evaluate(a.map, files, o);

  // Computed in another order (as ranks would), sent as bytes, merged in file order.
  std::vector<std::string> bytes(files.size());
  for (const std::size_t i : {2u, 0u, 1u}) bytes[i] = serialiseEvalPart(evaluateFile(a.map, files[i], o, i));
  EvalReport merged = evalReportFrame(o);
  for (std::size_t i = 0; i < files.size(); ++i) mergeEvalReport(merged, parseEvalPart(bytes[i], "part " + std::to_string(i)));
  finishEvalReport(merged, o);

  EXPECT_EQ(withoutRuntime(merged), withoutRuntime(whole));
  ASSERT_EQ(merged.models.size(), whole.models.size());
  for (std::size_t m = 0; m < whole.models.size(); ++m)
    for (std::size_t h = 0; h < whole.horizons_s.size(); ++h) {
      expectSameBits(merged.models[m].all.ml_fde[h], whole.models[m].all.ml_fde[h], "ml_fde");
      expectSameBits(merged.models[m].all.nll[h], whole.models[m].all.nll[h], "nll");
      expectSameBits(merged.models[m].interacting.wrmse[h], whole.models[m].interacting.wrmse[h], "wrmse");
    }
  expectSameBits(merged.models[0].all.route_kl, whole.models[0].all.route_kl, "route_kl");
  EXPECT_EQ(merged.breakdown.size(), whole.breakdown.size());
  EXPECT_EQ(merged.files, whole.files);
  EXPECT_EQ(merged.agents_per_step_mean, whole.agents_per_step_mean);
  EXPECT_EQ(merged.models[0].update_ms_steps.size(), whole.models[0].update_ms_steps.size());

  // Merged in another order, the files (and, in general, the sums' rounding) follow that order.
  EvalReport reversed = evalReportFrame(o);
  for (std::size_t i = files.size(); i-- > 0;) mergeEvalReport(reversed, parseEvalPart(bytes[i], "part"));
  EXPECT_EQ(reversed.files.front(), whole.files.back());
  EXPECT_EQ(reversed.samples, whole.samples);
}

TEST(EvalParts, BytesKeepEveryBitNaNAndInfinityIncluded) {
  const test::SimFiles a = test::simulatedRecording("scene2", 1);
  EvalReport part = evaluateFile(a.map, a.file, partOptions(), 0);
  ASSERT_GT(part.samples, 0u);
  part.models[0].all.nll[0].sum = std::numeric_limits<double>::infinity();
  part.models[1].all.nll[1].sum = std::nan("");
  part.models[2].all.ml_fde[0].sum = 0.1 + 0.2;  // not representable as a float
  const EvalReport back = parseEvalPart(serialiseEvalPart(part), "part");
  EXPECT_TRUE(std::isinf(back.models[0].all.nll[0].sum));
  EXPECT_TRUE(std::isnan(back.models[1].all.nll[1].sum));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(back.models[2].all.ml_fde[0].sum), std::bit_cast<std::uint64_t>(0.1 + 0.2));
  EXPECT_EQ(serialiseEvalPart(back), serialiseEvalPart(part));
  EXPECT_EQ(back.samples, part.samples);
  EXPECT_EQ(back.breakdown.size(), part.breakdown.size());
  EXPECT_EQ(back.models[0].route_calibration.pairs(), part.models[0].route_calibration.pairs());
}

TEST(EvalParts, BadBytesAndOtherShapesAreErrors) {
  EXPECT_THROW(parseEvalPart("not cbor at all", "rank 1"), Error);
  try {
    parseEvalPart("", "the results of rank 2");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rank 2"), std::string::npos) << e.what();
  }
  const test::SimFiles a = test::simulatedRecording("scene2", 1);
  EvalOptions o = partOptions();
  const EvalReport part = evaluateFile(a.map, a.file, o, 0);
  o.models = {"cv"};
  EvalReport other = evalReportFrame(o);
  EXPECT_THROW(mergeEvalReport(other, part), Error);
  std::ostringstream csv;
  o.interpret_csv = &csv;
  EXPECT_THROW(evaluateFile(a.map, a.file, o, 0), InputError);
  // Nothing to report: finishing says so.
  EvalReport empty = evalReportFrame(partOptions());
  EXPECT_THROW(finishEvalReport(empty, partOptions()), InputError);
}

}  // namespace
}  // namespace interplay
