#include "test_support.hpp"

#include <cstdlib>

namespace interplay::test {

std::filesystem::path sharedDataDir() {
  if (const char* env = std::getenv("INTERPLAY_SHARED_DATA"); env != nullptr && *env != '\0')
    return env;
  return std::filesystem::path(INTERPLAY_SHARED_DATA_DIR).lexically_normal();
}

std::string sharedData(const std::string& relative) { return (sharedDataDir() / relative).string(); }

bool haveSharedData() { return std::filesystem::is_directory(sharedDataDir()); }

}  // namespace interplay::test
