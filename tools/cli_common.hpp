#pragma once
// Helpers shared by the subcommands of the interplay program.
#include <chrono>
#include <string>
#include <utility>

namespace interplay::cli {

/// "LAT,LON" in degrees. Throws InputError naming the text.
std::pair<double, double> parseOrigin(const std::string& text);

/// Writes a file; an existing one is only replaced with force (else InputError).
void writeFileOnce(const std::string& path, const std::string& content, bool force);

/// A progress bar on stderr: done fraction, what runs now, elapsed time and ETA.
void progressBar(const std::string& what, double fraction, std::chrono::steady_clock::time_point t0);

}  // namespace interplay::cli
