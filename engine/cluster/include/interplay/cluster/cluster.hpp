#pragma once
// The processes of one run (docs/cluster.md). Under `mpirun -np R` (or `srun`) the interplay
// program runs as R cooperating ranks; without a launcher it is one process, as it always was. This
// module is the only code that knows about MPI: the commands ask it for their rank, for the
// deterministic assignment of work to ranks, and to collect serialised results in a fixed order,
// so that what rank 0 puts together does not depend on the number of ranks. Built without MPI
// (INTERPLAY_MPI=OFF), or started without a launcher, the same interface has one rank.
//
// The collective calls (gatherOnRoot, allGather, broadcast, anyOf) must be made by every rank in
// the same order, as in MPI.
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace interplay::cluster {

/// Joins the run for the lifetime of the object (MPI_Init / MPI_Finalize when the program was
/// started by an MPI launcher; nothing otherwise). One per program, in main(), before any other
/// call of this module.
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

/// This process's rank, 0 .. size() - 1 (0 without a launcher).
int rank();
/// The number of ranks (1 without a launcher).
int size();
inline bool isRoot() { return rank() == 0; }
/// "mpi" when this run has MPI ranks, "single" otherwise; "single (built without MPI)" when the
/// program cannot run under MPI at all.
std::string backend();

/// Items with costs (e.g. a recording's length) assigned to `ranks` ranks, balanced: the longest
/// first, each to the rank with the least cost so far (ties: the lower rank; equal costs: the
/// earlier item). Deterministic: every rank computes the same assignment without talking. Returns
/// the rank of every item. Throws InputError when ranks < 1 or a cost is negative or not finite.
std::vector<int> assignByCost(std::span<const double> costs, int ranks);
/// The items of one rank in an assignment, in increasing item order.
std::vector<std::size_t> itemsOf(const std::vector<int>& assignment, int rank);

/// Progress of the whole run, for one progress bar on rank 0: every rank reports how many units of
/// its own work it has done; rank 0 sees the sum over all ranks (the others' latest reports).
/// Cheap on every rank: the non-root ranks send at most one small message per 200 ms.
void reportProgress(std::uint64_t own_done);
/// On rank 0: the units done by all ranks (its own last report plus the others' latest). Elsewhere:
/// the own count.
std::uint64_t progressDone();

/// Every rank's `mine` on rank 0, in rank order (element r from rank r); the other ranks get an
/// empty vector. While rank 0 waits it calls `waiting` (if set) about every 50 ms with
/// progressDone(), so that its progress bar keeps moving.
std::vector<std::string> gatherOnRoot(const std::string& mine,
                                      const std::function<void(std::uint64_t)>& waiting = {});
/// Every rank's values, concatenated in rank order, on every rank.
std::vector<double> allGather(std::span<const double> mine);
/// Rank 0's `value` on every rank.
std::string broadcast(const std::string& value);
/// True on every rank when `mine` is true on any rank.
bool anyOf(bool mine);

/// Ends every rank of the run with `code` (MPI_Abort), for an error that leaves this rank unable
/// to take part in the next collective call; without ranks, exits the process.
[[noreturn]] void abortRun(int code);

}  // namespace interplay::cluster
