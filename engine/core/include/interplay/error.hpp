#pragma once
// The root of interplay's exception hierarchy. Messages name the file, line or id involved and what
// was expected, so a user can find the offending input without a debugger.

#include "interplay/export.h"

#include <stdexcept>
#include <string>

namespace interplay {

/// Root of every exception interplay throws on purpose.
class INTERPLAY_API Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A map file that cannot be read or used (unreadable, not OSM/JSON, nothing drivable in it).
class INTERPLAY_API MapError : public Error {
 public:
  using Error::Error;
};

/// Invalid input data other than maps: measurements, tracks, configuration, command-line values.
class INTERPLAY_API InputError : public Error {
 public:
  using Error::Error;
};

/// A geometric object that cannot be built (e.g. a polyline with fewer than two distinct points).
class INTERPLAY_API GeometryError : public Error {
 public:
  using Error::Error;
};

}  // namespace interplay
