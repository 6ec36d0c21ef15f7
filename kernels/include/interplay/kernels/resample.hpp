#pragma once
// Weights in log space, effective sample size, and systematic resampling with a parallel gather.
// Reductions and prefix sums use a fixed block decomposition (kBlock particles per block, blocks
// combined in index order), so results are bit-identical for any number of threads.

#include "interplay/kernels/particle_store.hpp"

#include <cstddef>
#include <cstdint>
#include <span>

namespace interplay::kernels {

/// Particles per block of every blocked reduction and scan (independent of the thread count).
inline constexpr std::size_t kBlock = 256;

/// log(sum(exp(log_w))), computed stably (max shift); NaN entries count as -inf, so the result is
/// -inf when every entry is -inf or NaN (or the span is empty), and +inf when an entry is +inf.
double logSumExp(std::span<const double> log_w);

/// Normalises log weights in place so that exp(log_w) sums to 1 and returns the log of the total
/// before normalisation. When the total is zero, NaN or infinite, leaves the weights untouched and
/// returns -inf (the caller re-initialises and says so). NaN entries count as -inf.
double normalizeLogWeights(std::span<double> log_w);

/// Effective sample size 1 / sum(w^2) of normalised log weights (NaN counts as -inf; 0 when every
/// weight is zero).
double effectiveSampleSize(std::span<const double> normalized_log_w);

/// Systematic resampling: draws M = ancestors.size() ancestors with positions (u0 + k) / M,
/// u0 in [0, 1), from normalised log weights (NaN counts as -inf). Parallel over blocks; the same as
/// the scalar inverse-CDF walk up to rounding of the block prefix sums (identical for any thread
/// count; exactly the scalar walk when the partial sums are exact). Never selects a zero-weight
/// particle. Throws std::invalid_argument when N = 0 < M, u0 is outside [0, 1), or the total weight
/// is zero or not finite.
void systematicResample(std::span<const double> normalized_log_w, double u0, std::span<std::uint32_t> ancestors);

/// Nested systematic resampling: the particles fall into classes (class_of[p] < C for each of the
/// N particles), and a joint draw has already chosen N ancestors (joint[i] < N). Each new particle i
/// gets an ancestor of the same class as joint[i], drawn by the own weights: the new particles of
/// class c, in index order, take the systematic draw (offset u0[c] in [0, 1)) of as many ancestors
/// from class c's members (in index order) weighted by own_log_w (any scale; NaN counts as -inf).
/// So every class keeps the joint draw's count, and within a class the own weights decide. A class
/// whose own weights are all zero keeps the joint draw there. Serial; writes out (N entries).
/// Throws std::invalid_argument on mismatched sizes or out-of-range classes or ancestors.
void nestedSystematicResample(std::span<const std::uint32_t> class_of, std::span<const std::uint32_t> joint,
                              std::span<const double> own_log_w, std::span<const double> u0,
                              std::span<std::uint32_t> out);

/// The shared inverse-CDF routine: given a non-decreasing CDF (last entry ~1) and sorted positions
/// in [0, 1), writes for every position the first index whose CDF exceeds it. Positions at or past
/// the last CDF value (rounding can leave it slightly below 1) get the first index attaining that
/// value, i.e. the last particle with non-zero weight (not blindly n-1, which may have weight 0).
void inverseCdf(std::span<const double> cdf, std::span<const double> positions, std::span<std::uint32_t> out);

/// dst(particle k) = src(particle ancestors[k]) for every field; log weights set to -log(N).
/// Parallel over particles. dst must have src's shape, be a different store, and ancestors.size()
/// must be N with every index < N (otherwise std::invalid_argument).
void gatherParticles(const ParticleStore& src, std::span<const std::uint32_t> ancestors, ParticleStore& dst);

/// The gather of blocked resampling: every agent slot k has its own ancestors,
/// dst(k, p) = src(k, ancestors[k * N + p]) for every field; log weights set to -log(N). With the
/// same row for every agent it is gatherParticles. Throws std::invalid_argument like
/// gatherParticles (ancestors.size() must be K * N).
void gatherAgentParticles(const ParticleStore& src, std::span<const std::uint32_t> ancestors, ParticleStore& dst);

}  // namespace interplay::kernels
