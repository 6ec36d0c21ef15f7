// The cluster interface over MPI (OpenMPI, MPICH): the only file of interplay that calls MPI.
//
// MPI is initialised only when a launcher started the program (mpirun, mpiexec, srun set the
// variables checked below); started by hand, the program is one process and never touches MPI, as
// in a build without it. Rank 0 receives everything on one tag: progress reports ('P') and results
// ('R'). MPI keeps the messages of one sender on one tag in order, so once a rank's result is in,
// none of its progress reports is still on the way, and nothing is left unreceived at the end.
#include "interplay/cluster/cluster.hpp"

#include "interplay/error.hpp"

#include <mpi.h>

#include <array>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <list>
#include <optional>
#include <thread>

namespace interplay::cluster {

namespace {

constexpr int kTag = 17;
constexpr char kProgress = 'P', kResult = 'R';

bool g_active = false;  // MPI initialised by this program
int g_rank = 0, g_size = 1;
std::vector<std::uint64_t> g_progress{0};               // latest count of every rank (rank 0)
std::vector<std::optional<std::string>> g_results{{}};  // results received early (rank 0)
std::chrono::steady_clock::time_point g_last_sent{};
struct Pending {
  std::array<char, 1 + sizeof(std::uint64_t)> buf{};
  MPI_Request request = MPI_REQUEST_NULL;
};
std::list<Pending> g_pending;  // progress reports in flight (non-root ranks)

bool startedByLauncher() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE", "MPI_LOCALNRANKS"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

void check(int rc, const char* what) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int len = 0;
  MPI_Error_string(rc, text, &len);
  throw Error(std::string("cluster: ") + what + " failed on rank " + std::to_string(g_rank) + ": " + std::string(text, static_cast<std::size_t>(len)));
}

int checkedCount(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(INT_MAX))
    throw Error(std::string("cluster: ") + what + " of " + std::to_string(n) + " bytes is larger than one MPI message (2 GiB)");
  return static_cast<int>(n);
}

// Rank 0: receives what has arrived, from every rank in turn, up to its result: a rank may already
// be on its next round of work, whose reports and result wait until this round's is taken.
void drain() {
  for (int src = 1; src < g_size; ++src) {
    const auto s = static_cast<std::size_t>(src);
    while (!g_results[s].has_value()) {
      int flag = 0;
      MPI_Status st;
      check(MPI_Iprobe(src, kTag, MPI_COMM_WORLD, &flag, &st), "MPI_Iprobe");
      if (!flag) break;
      int count = 0;
      check(MPI_Get_count(&st, MPI_BYTE, &count), "MPI_Get_count");
      std::string msg(static_cast<std::size_t>(count), '\0');
      check(MPI_Recv(msg.data(), count, MPI_BYTE, src, kTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "MPI_Recv");
      if (!msg.empty() && msg[0] == kProgress && msg.size() == 1 + sizeof(std::uint64_t)) {
        std::memcpy(&g_progress[s], msg.data() + 1, sizeof(std::uint64_t));
      } else if (!msg.empty() && msg[0] == kResult) {
        g_results[s] = msg.substr(1);
      } else {
        throw Error("cluster: rank 0 received a message it does not know from rank " + std::to_string(src));
      }
    }
  }
}

void finishPendingSends() {
  for (Pending& p : g_pending) check(MPI_Wait(&p.request, MPI_STATUS_IGNORE), "MPI_Wait");
  g_pending.clear();
}

}  // namespace

Session::Session(int& argc, char**& argv) {
  if (!startedByLauncher()) return;
  int provided = 0;
  // Only the main thread calls MPI (the filter's worker threads never do).
  check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  g_active = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
  g_progress.assign(static_cast<std::size_t>(g_size), 0);
  g_results.assign(static_cast<std::size_t>(g_size), std::nullopt);
}

Session::~Session() {
  if (!g_active) return;
  try {
    finishPendingSends();
  } catch (...) {
  }
  MPI_Finalize();
  g_active = false;
}

int rank() { return g_rank; }
int size() { return g_size; }
std::string backend() { return g_active ? "mpi" : "single"; }

void reportProgress(std::uint64_t own_done) {
  if (g_rank == 0) {
    g_progress[0] = own_done;
    if (g_size > 1) drain();
    return;
  }
  const auto now = std::chrono::steady_clock::now();
  if (now - g_last_sent < std::chrono::milliseconds(200)) return;
  g_last_sent = now;
  for (auto it = g_pending.begin(); it != g_pending.end();) {
    int done = 0;
    check(MPI_Test(&it->request, &done, MPI_STATUS_IGNORE), "MPI_Test");
    it = done ? g_pending.erase(it) : std::next(it);
  }
  Pending& p = g_pending.emplace_back();
  p.buf[0] = kProgress;
  std::memcpy(p.buf.data() + 1, &own_done, sizeof own_done);
  check(MPI_Isend(p.buf.data(), static_cast<int>(p.buf.size()), MPI_BYTE, 0, kTag, MPI_COMM_WORLD, &p.request), "MPI_Isend");
}

std::uint64_t progressDone() {
  if (g_rank != 0) return g_progress[0];
  if (g_size > 1) drain();
  std::uint64_t sum = 0;
  for (const std::uint64_t v : g_progress) sum += v;
  return sum;
}

std::vector<std::string> gatherOnRoot(const std::string& mine, const std::function<void(std::uint64_t)>& waiting) {
  if (g_size == 1) return {mine};
  if (g_rank != 0) {
    finishPendingSends();
    std::string msg(1, kResult);
    msg += mine;
    // Sent without blocking, then waited for asleep: a rank that is done early leaves its core
    // to the ranks still working (a blocking send of a large message spins until rank 0 takes it).
    MPI_Request request = MPI_REQUEST_NULL;
    check(MPI_Isend(msg.data(), checkedCount(msg.size(), "a result"), MPI_BYTE, 0, kTag, MPI_COMM_WORLD, &request), "MPI_Isend");
    for (int done = 0;;) {
      check(MPI_Test(&request, &done, MPI_STATUS_IGNORE), "MPI_Test");
      if (done) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return {};
  }
  g_results[0] = mine;
  while (true) {
    drain();
    bool all = true;
    for (const auto& r : g_results) all = all && r.has_value();
    if (all) break;
    if (waiting) waiting(progressDone());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::vector<std::string> out;
  for (auto& r : g_results) {
    out.push_back(std::move(*r));
    r.reset();
  }
  return out;
}

std::vector<double> allGather(std::span<const double> mine) {
  if (g_size == 1) return {mine.begin(), mine.end()};
  const int n = checkedCount(mine.size(), "a vector");
  std::vector<int> counts(static_cast<std::size_t>(g_size)), offsets(static_cast<std::size_t>(g_size), 0);
  check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
  std::size_t total = 0;
  for (std::size_t r = 0; r < counts.size(); ++r) {
    offsets[r] = checkedCount(total, "a gathered vector");
    total += static_cast<std::size_t>(counts[r]);
  }
  std::vector<double> out(total);
  check(MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, out.data(), counts.data(), offsets.data(), MPI_DOUBLE, MPI_COMM_WORLD),
        "MPI_Allgatherv");
  return out;
}

std::string broadcast(const std::string& value) {
  if (g_size == 1) return value;
  unsigned long long n = value.size();
  check(MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD), "MPI_Bcast");
  std::string out = g_rank == 0 ? value : std::string(static_cast<std::size_t>(n), '\0');
  check(MPI_Bcast(out.data(), checkedCount(out.size(), "a broadcast"), MPI_BYTE, 0, MPI_COMM_WORLD), "MPI_Bcast");
  return out;
}

bool anyOf(bool mine) {
  if (g_size == 1) return mine;
  int in = mine ? 1 : 0, out = 0;
  check(MPI_Allreduce(&in, &out, 1, MPI_INT, MPI_LOR, MPI_COMM_WORLD), "MPI_Allreduce");
  return out != 0;
}

void abortRun(int code) {
  if (g_active && g_size > 1) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

}  // namespace interplay::cluster
