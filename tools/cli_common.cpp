#include "cli_common.hpp"

#include "interplay/error.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace interplay::cli {

std::pair<double, double> parseOrigin(const std::string& text) {
  std::istringstream is(text);
  double lat = 0.0, lon = 0.0;
  char comma = 0;
  if (!(is >> lat >> comma >> lon) || comma != ',' || !(is >> std::ws).eof() || !std::isfinite(lat) ||
      !std::isfinite(lon) || std::abs(lat) > 90.0 || std::abs(lon) > 180.0)
    throw InputError("--origin '" + text + "': expected LAT,LON in degrees, e.g. 0,0 or 49.0,8.4");
  return {lat, lon};
}

void writeFileOnce(const std::string& path, const std::string& content, bool force) {
  if (!force && std::filesystem::exists(path))
    throw InputError(path + ": exists; not overwritten (pass --force to replace it)");
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError(path + ": cannot be written");
  out << content;
  if (!out) throw InputError(path + ": write failed");
}

void progressBar(const std::string& what, double fraction, std::chrono::steady_clock::time_point t0) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double eta = fraction > 0.0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  const int width = 30, filled = static_cast<int>(fraction * width);
  std::fprintf(stderr, "\r[%s%s] %5.1f%%  %-36s %5.0f s, ETA %4.0f s", std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(), 100.0 * fraction, what.c_str(), elapsed, eta);
  if (fraction >= 1.0) std::fprintf(stderr, "\n");
}

}  // namespace interplay::cli
