// The processes of a run (interplay/cluster/cluster.hpp): the assignment of work, and the
// collective calls. Plain, the suite runs as one rank; ctest also runs the ClusterRanks tests under
// `mpirun -np 3` (test mpi.cluster), where every rank checks what it received.
#include "interplay/cluster/cluster.hpp"
#include "interplay/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <numeric>
#include <string>

namespace interplay::cluster {
namespace {

// MPI for the whole program when a launcher started it (as the interplay program's main() does).
class SessionEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { session_ = std::make_unique<Session>(argc_, argv_); }
  void TearDown() override { session_.reset(); }

 private:
  char name_[5] = "test";
  char* args_[2] = {name_, nullptr};
  int argc_ = 1;
  char** argv_ = args_;
  std::unique_ptr<Session> session_;
};
[[maybe_unused]] ::testing::Environment* const g_env = ::testing::AddGlobalTestEnvironment(new SessionEnvironment);

double loadOf(const std::vector<int>& a, const std::vector<double>& costs, int rank) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i] == rank) s += costs[i];
  return s;
}

TEST(AssignByCost, LongestFirstToTheLeastLoaded) {
  // Sorted 7, 5, 4, 3, 3, 2 over 2 ranks: 7->0, 5->1, 4->1 (5 < 7), 3->0 (7 < 9), 3->1 (9 < 10), 2->0 (10 < 12): 12 and 12.
  const std::vector<double> costs{3, 7, 2, 5, 4, 3};
  const std::vector<int> a = assignByCost(costs, 2);
  ASSERT_EQ(a.size(), costs.size());
  EXPECT_EQ(a[1], 0);  // 7: first, to rank 0
  EXPECT_EQ(a[3], 1);  // 5: to the empty rank 1
  EXPECT_EQ(a[4], 1);  // 4: rank 1 has 5 < 7
  EXPECT_EQ(loadOf(a, costs, 0) + loadOf(a, costs, 1), 24.0);
  EXPECT_EQ(loadOf(a, costs, 0), 12.0);
  EXPECT_EQ(loadOf(a, costs, 1), 12.0);
}

TEST(AssignByCost, DeterministicTiesAndEveryRankUsed) {
  const std::vector<double> equal(7, 1.0);
  const std::vector<int> a = assignByCost(equal, 3);
  EXPECT_EQ(a, (std::vector<int>{0, 1, 2, 0, 1, 2, 0}));  // equal costs: in item order, round robin
  EXPECT_EQ(assignByCost(equal, 3), a);
  const std::vector<double> zeros(4, 0.0);  // unreadable files cost 0: still spread
  EXPECT_EQ(assignByCost(zeros, 2), (std::vector<int>{0, 1, 0, 1}));
  EXPECT_EQ(assignByCost(equal, 1), std::vector<int>(7, 0));
  EXPECT_EQ(assignByCost(std::vector<double>{}, 4), std::vector<int>{});
  // More ranks than items: the first ranks get one each.
  EXPECT_EQ(assignByCost(std::vector<double>{5, 9}, 4), (std::vector<int>{1, 0}));
}

TEST(AssignByCost, BalancedOnRecordingLikeLengths) {
  std::vector<double> costs;
  for (int i = 0; i < 40; ++i) costs.push_back(1000.0 + std::fmod(i * 7919.0, 5000.0));
  const double total = std::accumulate(costs.begin(), costs.end(), 0.0);
  for (const int ranks : {2, 3, 7}) {
    const std::vector<int> a = assignByCost(costs, ranks);
    double worst = 0.0;
    for (int r = 0; r < ranks; ++r) worst = std::max(worst, loadOf(a, costs, r));
    // Longest-first greedy: within the largest item of the ideal share.
    EXPECT_LE(worst, total / ranks + 6000.0) << ranks;
    std::size_t n = 0;
    for (int r = 0; r < ranks; ++r) n += itemsOf(a, r).size();
    EXPECT_EQ(n, costs.size());
  }
}

TEST(AssignByCost, BadInputIsAnError) {
  EXPECT_THROW(assignByCost(std::vector<double>{1.0}, 0), InputError);
  EXPECT_THROW(assignByCost(std::vector<double>{1.0, -1.0}, 2), InputError);
  EXPECT_THROW(assignByCost(std::vector<double>{std::nan("")}, 2), InputError);
}

TEST(ItemsOf, InItemOrder) {
  EXPECT_EQ(itemsOf({1, 0, 1, 1, 0}, 1), (std::vector<std::size_t>{0, 2, 3}));
  EXPECT_EQ(itemsOf({1, 0, 1, 1, 0}, 2), std::vector<std::size_t>{});
}

// The collective calls, on however many ranks the test runs.
TEST(ClusterRanks, TheLauncherRanksAreTheClusterRanks) {
  if (const char* n = std::getenv("OMPI_COMM_WORLD_SIZE"); n != nullptr && INTERPLAY_HAS_MPI) {
    EXPECT_EQ(size(), std::atoi(n));
    EXPECT_EQ(rank(), std::atoi(std::getenv("OMPI_COMM_WORLD_RANK")));
    EXPECT_EQ(backend(), "mpi");
  } else {
    EXPECT_EQ(size(), 1);
    EXPECT_EQ(rank(), 0);
  }
  EXPECT_EQ(isRoot(), rank() == 0);
}

TEST(ClusterRanks, GatherOnRootIsInRankOrder) {
  // Rank r sends r + 1 copies of its letter, so that the sizes differ too.
  const std::string mine(static_cast<std::size_t>(rank() + 1), static_cast<char>('a' + rank()));
  const std::vector<std::string> got = gatherOnRoot(mine);
  if (rank() != 0) {
    EXPECT_TRUE(got.empty());
    return;
  }
  ASSERT_EQ(got.size(), static_cast<std::size_t>(size()));
  for (int r = 0; r < size(); ++r) EXPECT_EQ(got[static_cast<std::size_t>(r)], std::string(static_cast<std::size_t>(r + 1), static_cast<char>('a' + r)));
}

TEST(ClusterRanks, ProgressOfEveryRankReachesRoot) {
  reportProgress(10 * static_cast<std::uint64_t>(rank() + 1));
  std::uint64_t seen = 0;
  // The reports are on their way while rank 0 waits for the results.
  const std::vector<std::string> got = gatherOnRoot("x", [&](std::uint64_t done) { seen = done; });
  if (rank() == 0) {
    const auto n = static_cast<std::uint64_t>(size());
    EXPECT_EQ(progressDone(), 10 * n * (n + 1) / 2);
    EXPECT_LE(seen, 10 * n * (n + 1) / 2);
  }
  reportProgress(0);
}

TEST(ClusterRanks, AllGatherBroadcastAnyOf) {
  const std::vector<double> mine(static_cast<std::size_t>(rank()) + 1, 0.5 + rank());
  const std::vector<double> all = allGather(mine);
  std::vector<double> expect;
  for (int r = 0; r < size(); ++r)
    for (int k = 0; k <= r; ++k) expect.push_back(0.5 + r);
  EXPECT_EQ(all, expect);
  EXPECT_EQ(broadcast(rank() == 0 ? std::string("from root") : std::string("ignored")), "from root");
  EXPECT_TRUE(anyOf(rank() == size() - 1));
  EXPECT_FALSE(anyOf(false));
}

}  // namespace
}  // namespace interplay::cluster
