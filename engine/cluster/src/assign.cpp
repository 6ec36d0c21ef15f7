// The parts of the cluster interface that need no communication (both builds).
#include "interplay/cluster/cluster.hpp"

#include "interplay/error.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace interplay::cluster {

std::vector<int> assignByCost(std::span<const double> costs, int ranks) {
  if (ranks < 1) throw InputError("cluster: cannot assign work to " + std::to_string(ranks) + " ranks");
  for (std::size_t i = 0; i < costs.size(); ++i)
    if (!std::isfinite(costs[i]) || costs[i] < 0.0)
      throw InputError("cluster: item " + std::to_string(i) + " has the cost " + std::to_string(costs[i]) +
                       " (a cost is finite and not negative)");
  std::vector<std::size_t> order(costs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  std::vector<double> load(static_cast<std::size_t>(ranks), 0.0);
  std::vector<std::size_t> count(static_cast<std::size_t>(ranks), 0);
  std::vector<int> out(costs.size(), 0);
  for (const std::size_t item : order) {
    std::size_t best = 0;  // least load; ties: fewer items, then the lower rank
    for (std::size_t r = 1; r < load.size(); ++r)
      if (load[r] < load[best] || (load[r] == load[best] && count[r] < count[best])) best = r;
    out[item] = static_cast<int>(best);
    load[best] += costs[item];
    ++count[best];
  }
  return out;
}

std::vector<std::size_t> itemsOf(const std::vector<int>& assignment, int rank) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < assignment.size(); ++i)
    if (assignment[i] == rank) out.push_back(i);
  return out;
}

}  // namespace interplay::cluster
