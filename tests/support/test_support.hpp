#pragma once
// Shared helpers of the test suites: where the shared data lives, and skipping when it is absent.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace interplay::test {

/// The shared data folder: $INTERPLAY_SHARED_DATA if set, else ../shared/data beside the sources.
std::filesystem::path sharedDataDir();

/// Path of a file under the shared data folder (it may not exist).
std::string sharedData(const std::string& relative);

/// True when the shared data folder exists.
bool haveSharedData();

}  // namespace interplay::test

/// Skips the current test, with the reason, when ../shared/data is absent.
#define INTERPLAY_REQUIRE_SHARED_DATA()                                                      \
  do {                                                                                       \
    if (!::interplay::test::haveSharedData())                                                \
      GTEST_SKIP() << "shared data not found at " << ::interplay::test::sharedDataDir()      \
                   << " (set INTERPLAY_SHARED_DATA to run the tests on recorded maps)";      \
  } while (false)
