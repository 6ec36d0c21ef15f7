// The cluster interface of a build without MPI: one rank.
#include "interplay/cluster/cluster.hpp"

#include <cstdlib>

namespace interplay::cluster {

namespace {
std::uint64_t g_done = 0;
}

Session::Session(int&, char**&) {}
Session::~Session() = default;

int rank() { return 0; }
int size() { return 1; }
std::string backend() { return "single (built without MPI)"; }

void reportProgress(std::uint64_t own_done) { g_done = own_done; }
std::uint64_t progressDone() { return g_done; }

std::vector<std::string> gatherOnRoot(const std::string& mine, const std::function<void(std::uint64_t)>&) { return {mine}; }
std::vector<double> allGather(std::span<const double> mine) { return {mine.begin(), mine.end()}; }
std::string broadcast(const std::string& value) { return value; }
bool anyOf(bool mine) { return mine; }
void abortRun(int code) { std::exit(code); }

}  // namespace interplay::cluster
