// Log-weight normalisation, effective sample size, systematic resampling and the particle gather.
//
// Determinism: every reduction and prefix sum is cut into blocks of kBlock consecutive particles.
// Each block's partial result is computed serially inside the block (in particle order) and written
// to its own slot of a per-block array; the slots are then combined serially in block order. The
// decomposition depends only on N, never on the thread count or on how TBB groups blocks into tasks,
// so the floating-point results are bit-identical for any number of threads.
//
// Allocation: the only allocations are the per-block scratch vectors (one double or index per block,
// i.e. N / 256 entries) below; everything per particle works in the caller's spans. The CDF of one
// block and a chunk of positions live on the stack (kBlock doubles each).

#include "interplay/kernels/resample.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace interplay::kernels {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

std::size_t blockCount(std::size_t n) { return (n + kBlock - 1) / kBlock; }

/// Up to this many blocks (N <= 1024, which covers the paper's N = 1000) a kernel runs serially:
/// waking TBB workers costs more than the work (measured: normalise + ESS at N = 1000 takes 9 us
/// serially, 16 us on 2 threads). The blocks and their combination order are the same either way,
/// so this changes timing only, never results.
constexpr std::size_t kSerialBlocks = 4;

/// Runs f(block) for every block in [0, blocks). Which thread runs which block does not matter: each
/// block writes only its own outputs.
template <class F>
void forEachBlock(std::size_t blocks, F&& f) {
  if (blocks <= kSerialBlocks) {
    for (std::size_t b = 0; b < blocks; ++b) f(b);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t b = r.begin(); b != r.end(); ++b) f(b);
                    });
}

/// Linear weight of a log weight; NaN counts as -inf (weight 0).
inline double weightOf(double log_w) { return std::isnan(log_w) ? 0.0 : std::exp(log_w); }

/// Sum of the linear weights of block b, in particle order. Used both for the block sums and to
/// build the block's CDF slice, so that the slice's last entry equals the next block's offset exactly.
double blockWeightSum(std::span<const double> log_w, std::size_t b) {
  const std::size_t begin = b * kBlock, end = std::min(log_w.size(), begin + kBlock);
  double s = 0.0;
  for (std::size_t i = begin; i < end; ++i) s += weightOf(log_w[i]);
  return s;
}

/// Position k of the systematic grid. One expression shared by every use, so that block boundaries
/// and the inverse-CDF search agree to the bit.
inline double gridPosition(double u0, std::size_t k, std::size_t m) {
  return (u0 + static_cast<double>(k)) / static_cast<double>(m);
}

/// First k in [0, m] with gridPosition(k) >= t. The grid is non-decreasing in k (rounding is
/// monotone), so start from the real-arithmetic estimate and correct by a few steps.
std::size_t firstGridIndexAtLeast(double t, double u0, std::size_t m) {
  const double est = std::ceil(t * static_cast<double>(m) - u0);
  std::size_t k = est <= 0.0 ? 0 : (est >= static_cast<double>(m) ? m : static_cast<std::size_t>(est));
  while (k > 0 && gridPosition(u0, k - 1, m) >= t) --k;
  while (k < m && gridPosition(u0, k, m) < t) ++k;
  return k;
}

/// log(sum(exp(log_w))) split as max + log(sum(exp(log_w - max))). Keeping the two parts apart lets
/// normalisation compute (x - max) - log_sum: x - max is exact for nearby weights, whereas
/// x - (max + log_sum) would inherit the rounding of a large total (an ulp of 1e5 is 1.5e-11, so
/// log weights near -1e5 would lose ~1e-11 relative accuracy).
struct SplitLogSum {
  double max;      // -inf when every entry is -inf or NaN; +inf when an entry is +inf
  double log_sum;  // log of the shifted sum, in [0, log N]; 0 when max is not finite
};

SplitLogSum splitLogSumExp(std::span<const double> log_w) {
  const std::size_t n = log_w.size();
  if (n == 0) return {kNegInf, 0.0};
  const std::size_t blocks = blockCount(n);

  // Pass 1: the maximum (NaN ignored). Max is exact in any order; blocked anyway to stay parallel.
  std::vector<double> partial(blocks);
  forEachBlock(blocks, [&](std::size_t b) {
    const std::size_t begin = b * kBlock, end = std::min(n, begin + kBlock);
    double m = kNegInf;
    for (std::size_t i = begin; i < end; ++i)
      if (log_w[i] > m) m = log_w[i];  // false for NaN
    partial[b] = m;
  });
  double mx = kNegInf;
  for (const double m : partial) mx = std::max(mx, m);
  if (!std::isfinite(mx)) return {mx, 0.0};  // all -inf/NaN, or a +inf entry

  // Pass 2: sum of exp(x - max), shifted so the largest term is exactly 1 (no overflow, and
  // weights like -1e5 do not underflow to 0).
  forEachBlock(blocks, [&](std::size_t b) {
    const std::size_t begin = b * kBlock, end = std::min(n, begin + kBlock);
    double s = 0.0;
    for (std::size_t i = begin; i < end; ++i)
      if (!std::isnan(log_w[i])) s += std::exp(log_w[i] - mx);
    partial[b] = s;
  });
  double sum = 0.0;
  for (const double s : partial) sum += s;  // serial, in block order
  return {mx, std::log(sum)};
}

}  // namespace

double logSumExp(std::span<const double> log_w) {
  const SplitLogSum s = splitLogSumExp(log_w);
  return s.max + s.log_sum;
}

double normalizeLogWeights(std::span<double> log_w) {
  const SplitLogSum s = splitLogSumExp(log_w);
  const double total = s.max + s.log_sum;
  // Zero (-inf), infinite or NaN totals cannot be normalised; the caller re-initialises.
  if (!std::isfinite(total)) return kNegInf;
  const std::size_t n = log_w.size();
  forEachBlock(blockCount(n), [&](std::size_t b) {
    const std::size_t begin = b * kBlock, end = std::min(n, begin + kBlock);
    for (std::size_t i = begin; i < end; ++i)
      log_w[i] = std::isnan(log_w[i]) ? kNegInf : (log_w[i] - s.max) - s.log_sum;
  });
  return total;
}

double effectiveSampleSize(std::span<const double> normalized_log_w) {
  const std::size_t n = normalized_log_w.size();
  if (n == 0) return 0.0;
  const std::size_t blocks = blockCount(n);
  std::vector<double> partial(blocks);
  forEachBlock(blocks, [&](std::size_t b) {
    const std::size_t begin = b * kBlock, end = std::min(n, begin + kBlock);
    double s = 0.0;
    for (std::size_t i = begin; i < end; ++i) {
      const double w = weightOf(normalized_log_w[i]);
      s += w * w;
    }
    partial[b] = s;
  });
  double sum = 0.0;
  for (const double s : partial) sum += s;
  // All weights zero means the weights were not normalisable: report no effective particles.
  return sum > 0.0 ? 1.0 / sum : 0.0;
}

void inverseCdf(std::span<const double> cdf, std::span<const double> positions, std::span<std::uint32_t> out) {
  if (out.size() != positions.size())
    throw std::invalid_argument("inverseCdf: " + std::to_string(positions.size()) + " positions but " +
                                std::to_string(out.size()) + " outputs");
  if (positions.empty()) return;
  if (cdf.empty()) throw std::invalid_argument("inverseCdf: empty CDF");
  const std::size_t n = cdf.size();
  // Positions past the last CDF value (rounding leaves it slightly below 1) go to the first index
  // that attains that value, i.e. the last particle with non-zero weight. Clamping to n - 1 instead
  // would resurrect trailing zero-weight (-inf) particles.
  const auto clamp_to =
      static_cast<std::uint32_t>(std::lower_bound(cdf.begin(), cdf.end(), cdf[n - 1]) - cdf.begin());
  // Positions are sorted, so one forward walk over the CDF serves them all: O(n + m).
  std::size_t i = 0;
  for (std::size_t k = 0; k < positions.size(); ++k) {
    while (i < n && cdf[i] <= positions[k]) ++i;
    out[k] = i < n ? static_cast<std::uint32_t>(i) : clamp_to;
  }
}

void systematicResample(std::span<const double> normalized_log_w, double u0, std::span<std::uint32_t> ancestors) {
  const std::size_t n = normalized_log_w.size(), m = ancestors.size();
  if (m == 0) return;
  if (n == 0) throw std::invalid_argument("systematicResample: no particles to draw from");
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("systematicResample: more particles than 32-bit ancestor indices");
  if (!(u0 >= 0.0 && u0 < 1.0))
    throw std::invalid_argument("systematicResample: u0 = " + std::to_string(u0) + " is not in [0, 1)");
  const std::size_t blocks = blockCount(n);

  // Block sums in parallel, then a serial exclusive scan: offset[b] = CDF value before block b.
  std::vector<double> offset(blocks + 1);
  forEachBlock(blocks, [&](std::size_t b) { offset[b + 1] = blockWeightSum(normalized_log_w, b); });
  offset[0] = 0.0;
  // The last block across which the CDF strictly increases; after it the CDF is flat at the total.
  std::size_t last_positive = blocks;
  for (std::size_t b = 0; b < blocks; ++b) {
    offset[b + 1] += offset[b];
    if (offset[b + 1] > offset[b]) last_positive = b;
  }
  const double total = offset[blocks];
  if (last_positive == blocks || !std::isfinite(total))
    throw std::invalid_argument("systematicResample: total weight is zero or not finite (normalise first)");

  // The (implicit) global CDF is cdf[i] = offset[block(i)] + partial sum of i's block up to i, so the
  // last entry of block b equals offset[b + 1] exactly. The first index whose CDF exceeds a position
  // p therefore lies in block b iff offset[b] <= p < offset[b + 1]; positions at or past the total go
  // to the last block across which the CDF increases (inverseCdf's clamp lands in that block too). Each block finds its range of grid indices and answers it with
  // the shared inverseCdf on its own CDF slice -- the same answers as inverseCdf on the whole CDF.
  forEachBlock(blocks, [&](std::size_t b) {
    if (b > last_positive) return;
    const std::size_t k_begin = b == 0 ? 0 : firstGridIndexAtLeast(offset[b], u0, m);
    const std::size_t k_end = b == last_positive ? m : firstGridIndexAtLeast(offset[b + 1], u0, m);
    if (k_begin >= k_end) return;

    const std::size_t begin = b * kBlock, len = std::min(n, begin + kBlock) - begin;
    std::array<double, kBlock> cdf;
    double s = 0.0;
    for (std::size_t i = 0; i < len; ++i) {
      s += weightOf(normalized_log_w[begin + i]);  // same order as blockWeightSum
      cdf[i] = offset[b] + s;
    }
    // Positions in chunks of kBlock (M may be much larger than N, all landing in one block).
    std::array<double, kBlock> pos;
    for (std::size_t k0 = k_begin; k0 < k_end; k0 += kBlock) {
      const std::size_t cnt = std::min(kBlock, k_end - k0);
      for (std::size_t j = 0; j < cnt; ++j) pos[j] = gridPosition(u0, k0 + j, m);
      const std::span<std::uint32_t> out = ancestors.subspan(k0, cnt);
      inverseCdf(std::span<const double>(cdf.data(), len), std::span<const double>(pos.data(), cnt), out);
      for (auto& a : out) a += static_cast<std::uint32_t>(begin);
    }
  });
}

namespace {

void checkGatherShapes(const char* who, const ParticleStore& src, const ParticleStore& dst) {
  if (&src == &dst) throw std::invalid_argument(std::string(who) + ": source and destination must differ");
  if (dst.particles() != src.particles() || dst.agents() != src.agents())
    throw std::invalid_argument(std::string(who) + ": destination shape differs from the source");
}

void checkAncestors(const char* who, std::span<const std::uint32_t> ancestors, std::size_t expected, std::size_t n) {
  if (ancestors.size() != expected)
    throw std::invalid_argument(std::string(who) + ": " + std::to_string(ancestors.size()) + " ancestors for " +
                                std::to_string(expected) + " entries");
  // Checked up front (cheap next to the gather) so that a bad index is an error, not a wild read.
  for (const std::uint32_t a : ancestors)
    if (a >= n) throw std::invalid_argument(std::string(who) + ": ancestor " + std::to_string(a) + " out of range");
}

/// The shared gather: dst(agent k, particle p) = src(agent k, particle ancestor(k, p)) for every
/// field, log weights uniform. `ancestorOf(k)` gives agent k's row of N ancestors.
template <class Row>
void gatherRows(const ParticleStore& src, Row&& ancestorOf, ParticleStore& dst) {
  const std::size_t n = src.particles(), agents = src.agents();
  if (n == 0) return;
  const double uniform_log_w = -std::log(static_cast<double>(n));
  forEachBlock(blockCount(n), [&](std::size_t b) {
    const std::size_t begin = b * kBlock, end = std::min(n, begin + kBlock);
    // Field by field within an agent slot: each inner loop writes one contiguous run.
    for (std::size_t k = 0; k < agents; ++k) {
      const std::size_t base = k * n;
      const std::uint32_t* anc = ancestorOf(k);
      const auto copy = [&](const auto& from, auto& to) {
        for (std::size_t p = begin; p < end; ++p) to[base + p] = from[base + anc[p]];
      };
      copy(src.x, dst.x);
      copy(src.y, dst.y);
      copy(src.theta, dst.theta);
      copy(src.v, dst.v);
      copy(src.route_s, dst.route_s);
      copy(src.accel, dst.accel);
      copy(src.yaw_rate, dst.yaw_rate);
      copy(src.route, dst.route);
      copy(src.maneuver, dst.maneuver);
      copy(src.influence, dst.influence);
    }
    for (std::size_t p = begin; p < end; ++p) dst.log_weight[p] = uniform_log_w;
  });
}

}  // namespace

void gatherParticles(const ParticleStore& src, std::span<const std::uint32_t> ancestors, ParticleStore& dst) {
  checkGatherShapes("gatherParticles", src, dst);
  checkAncestors("gatherParticles", ancestors, src.particles(), src.particles());
  gatherRows(src, [&](std::size_t) { return ancestors.data(); }, dst);
}

void gatherAgentParticles(const ParticleStore& src, std::span<const std::uint32_t> ancestors, ParticleStore& dst) {
  checkGatherShapes("gatherAgentParticles", src, dst);
  const std::size_t n = src.particles();
  checkAncestors("gatherAgentParticles", ancestors, src.agents() * n, n);
  gatherRows(src, [&](std::size_t k) { return ancestors.data() + k * n; }, dst);
}

void nestedSystematicResample(std::span<const std::uint32_t> class_of, std::span<const std::uint32_t> joint,
                              std::span<const double> own_log_w, std::span<const double> u0,
                              std::span<std::uint32_t> out) {
  const std::size_t n = class_of.size(), classes = u0.size();
  if (joint.size() != n || own_log_w.size() != n || out.size() != n)
    throw std::invalid_argument("nestedSystematicResample: " + std::to_string(n) + " class ids, " +
                                std::to_string(joint.size()) + " joint ancestors, " + std::to_string(own_log_w.size()) +
                                " weights and " + std::to_string(out.size()) + " outputs");
  if (n > std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("nestedSystematicResample: more particles than 32-bit ancestor indices");
  for (std::size_t p = 0; p < n; ++p) {
    if (class_of[p] >= classes)
      throw std::invalid_argument("nestedSystematicResample: particle " + std::to_string(p) + " has class " +
                                  std::to_string(class_of[p]) + " of " + std::to_string(classes));
    if (joint[p] >= n)
      throw std::invalid_argument("nestedSystematicResample: joint ancestor " + std::to_string(joint[p]) +
                                  " of " + std::to_string(n) + " particles");
  }
  // Counting sorts: the members of each class and the new particles of each class, in index order.
  std::vector<std::uint32_t> member_begin(classes + 1, 0), new_begin(classes + 1, 0), members(n), fresh(n);
  for (std::size_t p = 0; p < n; ++p) {
    ++member_begin[class_of[p] + 1];
    ++new_begin[class_of[joint[p]] + 1];
  }
  for (std::size_t c = 0; c < classes; ++c) {
    member_begin[c + 1] += member_begin[c];
    new_begin[c + 1] += new_begin[c];
  }
  {
    std::vector<std::uint32_t> m(member_begin.begin(), member_begin.end() - 1), f(new_begin.begin(), new_begin.end() - 1);
    for (std::size_t p = 0; p < n; ++p) {
      members[m[class_of[p]]++] = static_cast<std::uint32_t>(p);
      fresh[f[class_of[joint[p]]]++] = static_cast<std::uint32_t>(p);
    }
  }
  std::copy(joint.begin(), joint.end(), out.begin());
  std::vector<double> log_w;
  std::vector<std::uint32_t> draw;
  for (std::size_t c = 0; c < classes; ++c) {
    const std::size_t draws = new_begin[c + 1] - new_begin[c];
    if (draws == 0) continue;
    if (!(u0[c] >= 0.0 && u0[c] < 1.0))
      throw std::invalid_argument("nestedSystematicResample: u0 = " + std::to_string(u0[c]) + " of class " +
                                  std::to_string(c) + " is not in [0, 1)");
    const std::size_t begin = member_begin[c], size = member_begin[c + 1] - begin;
    log_w.resize(size);
    for (std::size_t j = 0; j < size; ++j) log_w[j] = own_log_w[members[begin + j]];
    if (!std::isfinite(normalizeLogWeights(log_w))) continue;  // no own weight here: the joint draw stays
    draw.resize(draws);
    systematicResample(log_w, u0[c], draw);
    for (std::size_t k = 0; k < draws; ++k) out[fresh[new_begin[c] + k]] = members[begin + draw[k]];
  }
}

}  // namespace interplay::kernels
