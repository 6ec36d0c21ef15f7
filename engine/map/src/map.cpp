#include "interplay/map/map.hpp"

#include "interplay/error.hpp"

#include <algorithm>

namespace interplay {

std::pair<Vec2, Vec2> Lane::crossSectionAt(double s_m) const {
  const double s = std::clamp(s_m, 0.0, length());
  const std::size_t i = centerline.segmentAt(s);
  const auto& cs = centerline.arcLengths();
  const double len = cs[i + 1] - cs[i];
  const double t = len > 0.0 ? std::clamp((s - cs[i]) / len, 0.0, 1.0) : 0.0;
  const auto& L = left.points();
  const auto& R = right.points();
  return {L[i] + t * (L[i + 1] - L[i]), R[i] + t * (R[i + 1] - R[i])};
}

double Lane::widthAt(double s_m) const {
  const auto [l, r] = crossSectionAt(s_m);
  return (l - r).norm();
}

std::vector<Vec2> Lane::outline(double s0_m, double s1_m) const {
  std::vector<Vec2> forward, back;  // along the right bound, along the left bound
  auto section = [&](double s) {
    const auto [l, r] = crossSectionAt(s);
    back.push_back(l);
    forward.push_back(r);
  };
  section(s0_m);
  for (double s : centerline.arcLengths())
    if (s > s0_m && s < s1_m) section(s);
  section(s1_m);
  forward.insert(forward.end(), back.rbegin(), back.rend());
  return forward;
}

const Lane& Map::lane(LaneIndex index) const {
  if (index >= lanes_.size())
    throw InputError(source_ + ": lane index " + std::to_string(index) + " out of range (map has " +
                     std::to_string(lanes_.size()) + " lanes)");
  return lanes_[index];
}

std::optional<LaneIndex> Map::find(LaneId id) const {
  const auto it = by_id_.find(id);
  if (it == by_id_.end()) return std::nullopt;
  return it->second;
}

std::span<const std::uint32_t> Map::overlapsOf(LaneIndex index) const {
  if (index >= overlaps_of_.size()) return {};
  return overlaps_of_[index];
}

std::vector<LaneIndex> Map::entryLanes() const {
  std::vector<LaneIndex> out;
  for (LaneIndex i = 0; i < lanes_.size(); ++i)
    if (lanes_[i].predecessors.empty()) out.push_back(i);
  return out;
}

}  // namespace interplay
