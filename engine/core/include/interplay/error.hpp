#pragma once
// The root of interplay's exception hierarchy. Messages name the file, line or id involved and what
// was expected, so a user can find the offending input without a debugger.

#include <stdexcept>
#include <string>

namespace interplay {

/// Root of every exception interplay throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A map file that cannot be read or used (unreadable, not OSM/JSON, nothing drivable in it).
class MapError : public Error {
 public:
  using Error::Error;
};

/// Invalid input data other than maps: measurements, tracks, configuration, command-line values.
class InputError : public Error {
 public:
  using Error::Error;
};

/// A geometric object that cannot be built (e.g. a polyline with fewer than two distinct points).
class GeometryError : public Error {
 public:
  using Error::Error;
};

}  // namespace interplay
