// The cluster interface of a build without MPI: one rank.
#include "interplay/cluster/cluster.hpp"

#include <cstdlib>
#include <iostream>

namespace interplay::cluster {

namespace {
std::uint64_t g_done = 0;
}

// Started by mpirun with several ranks, every copy would do the whole work and write the same
// files: refuse, saying why.
Session::Session(int&, char**&) {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    const char* n = std::getenv(v);
    if (n != nullptr && std::atoi(n) > 1) {
      std::cerr << "interplay: started as one of " << n << " MPI ranks (" << v << "), but built without MPI "
                << "(INTERPLAY_MPI=OFF): run it without the launcher, or build it with MPI (docs/cluster.md)\n";
      std::exit(2);
    }
  }
}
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
