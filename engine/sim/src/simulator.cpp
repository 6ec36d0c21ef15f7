// The traffic simulator's driver model. It is deliberately independent of the engine's action model
// (no IDM, no eq. 5, no conflict bounds from interplay/kernels): evaluations of the engine on these
// scenes would otherwise be circular.
//
// Every vehicle drives on the centreline of its route (arc length s of its centre, speed v). Each
// step of dt, every constraint below gives an upper bound on the speed v1 at the end of the step;
// the smallest one wins, the acceleration (v1 - v) / dt is limited to [-1.5 b, a_max] (b: comfort
// deceleration) and s advances by the trapezoid (or by the stopping distance when v reaches 0 within
// the step). All vehicles are updated simultaneously from the states at the start of the step.
//
// - Free driving: a = a_max * min(1, 2 (V - v) / V), at least -b: full acceleration up to half the
//   desired speed V, then a linear approach to V.
// - Curves: the curve speed sqrt(lat_accel_max / |kappa|) at every point ahead within the braking
//   distance, reached with the comfort deceleration: v1 <= sqrt(vc(s')^2 + 2 b (s' - s - v dt)).
//   kappa is the path's curvature averaged over +-1.5 m and then maximised over +-1.5 m, so that the
//   full curvature of an arc holds from its very start while a small kink at a lane joint (a
//   spike of one vertex) is diluted to nothing.
// - Car following (Gipps' safe speed): behind the nearest vehicle ahead whose centre, rear or front
//   lies on a lane of the follower's route at or after the follower's lane (positions mapped by
//   shared lane ids),
//     v1 <= -b tau + sqrt(b^2 tau^2 + b (2 (gap - min_gap) - v tau + v_l^2 / b_hat)),
//   gap = bumper-to-bumper distance, tau = reaction time, b_hat = 1.5 b (the leader is assumed to
//   brake at most as hard as the follower can). Behind a standing leader the follower instead
//   closes up to a stop point min_gap behind it (Gipps' speed would only creep towards it).
// - Stop points: braking to stand exactly at a point (v1 bounded so that after the step the vehicle
//   can still stop there at b). Stop points are (a) the next yield point the vehicle has not yet
//   decided to pass, (b) the entry of a conflict area that another vehicle occupies, if the
//   vehicle can still stop before it at 1.5 b (courtesy braking; never for its own leader), and
//   (c) min_gap behind a standing leader.
//
// Yielding. For every pair of vehicles, relateRoutes on their TRUE routes gives the conflict areas
// and who has priority (map knowledge). Each area where a vehicle lacks priority (or where priority
// is negotiated) belongs to a yield point: the last stop/yield line on its route up to 30 m before
// the area's entry (the vehicle stands with its front at the line), else a virtual line 1 m before
// the entry. Every must_stop line is a yield point too; a give-way line where no other vehicle of
// the scene ever conflicts is ignored (nobody to look for). An undecided vehicle brakes for its next
// yield point; within 3 m of it (the driver looks once it is close, having slowed down) it decides
// every step by gap acceptance: it goes only if, for every area of the point, no vehicle is inside
// and no vehicle that will still reach the area (not yet past its exit) arrives within the critical
// gap (time to the entry at its current speed; a standing vehicle never arrives). For negotiated
// areas (first come, first served, all-way stops) the other vehicle blocks only when it has decided
// to go, or when it has been waiting at its own yield point longer (ties: the lower vehicle index).
// At a must_stop line the vehicle first stands for 1 s. Once decided, it commits. A vehicle that can
// no longer stop before its yield point even at 1.5 b commits too (it does not overshoot the line).
//
// Per-driver randomness: every DriverParams field is multiplied by (1 + variation * z), z ~ N(0, 1)
// clamped to [-2, 2], keyed by (seed, vehicle id). Vehicles appear at the first step at or after
// their start time and leave when their centre reaches the end of their route. Passing orders: per
// pair, on the first conflict area along the lower-index vehicle's route, whose front got there first.

#include "interplay/sim/simulator.hpp"

#include "interplay/core/geometry.hpp"
#include "interplay/error.hpp"
#include "interplay/kernels/random.hpp"
#include "interplay/routing/route_relations.hpp"
#include "interplay/routing/route.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace interplay {

namespace {

using kernels::RandomPurpose;
using kernels::RandomStream;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Tags in the particle field of the random key, far above any particle index of the engine, so that
// the simulator's draws never coincide with the filter's even when the seeds are equal.
constexpr std::uint32_t kDriverStream = 0xF51A0001u;
constexpr std::uint32_t kNoiseStream = 0xF51A0002u;

constexpr double kMaxBrakeFactor = 1.5;     // hardest braking relative to the comfort deceleration
constexpr double kLeaderBrakeFactor = 1.5;  // Gipps' b_hat relative to the follower's comfort deceleration
constexpr double kCurveStep_m = 0.25;       // sampling of the curve speed profile
constexpr double kCurveWindow_m = 1.5;      // half-width of the curvature mean and max filters
constexpr double kStraight_1pm = 1e-4;      // curvatures below this are straight
constexpr double kStopReach_m = 30.0;       // a stop line serves conflict areas this far after it
constexpr double kVirtualLine_m = 1.0;      // without a line, stand this far before the area's entry
constexpr double kDecisionZone_m = 3.0;     // gap acceptance starts this close to the yield point
constexpr double kMustStopHold_s = 1.0;
constexpr double kStandingSpeed_mps = 1e-3;
constexpr double kStandingLeader_mps = 0.1;  // a slower leader is treated as standing
constexpr double kNeverArrives_mps = 0.1;   // slower vehicles are not expected at the area
constexpr double kCourtesyMargin_m = 0.5;   // courtesy stops keep this much before an occupied area
constexpr double kHeadingChord_m = 0.5;

enum class Right { Mine, Theirs, Negotiated };

/// One conflict area as seen from one vehicle.
struct Conflict {
  std::size_t other = 0;           // vehicle index
  std::size_t other_conflict = 0;  // index of the same area in the other vehicle's list
  double entry_s = 0.0, exit_s = 0.0;
  double other_entry_s = 0.0, other_exit_s = 0.0;
  Right right = Right::Negotiated;
  int yield_point = -1;            // index into Vehicle::yields, -1 when the vehicle has priority
};

/// Where a vehicle stands (centre arc length) when it gives way, and its decision there.
struct YieldPoint {
  double stop_s = 0.0;
  bool must_stop = false;
  std::vector<std::size_t> conflicts;
  bool committed = false;
  double held_s = 0.0;         // time stood at a must_stop line
  double waiting_since = kInf; // first time it stood in the decision zone
};

enum class Presence { NotYet, Driving, Left };

struct Vehicle {
  const ScriptedVehicle* script = nullptr;
  DriverParams p;
  Route route;
  std::vector<double> curve_speed;  // at k * kCurveStep_m
  std::vector<Conflict> conflicts;  // grouped by the other vehicle, each group in route order
  std::vector<YieldPoint> yields;   // sorted by stop_s
  Presence presence = Presence::NotYet;
  double s = 0.0, v = 0.0;
  std::vector<double> hist_t, hist_s;  // for passing orders
  std::vector<TrajectoryPoint> points;

  double halfLength() const { return 0.5 * script->length_m; }
  /// True when some part of the vehicle is between the two arc lengths of its route.
  bool occupies(double entry_s, double exit_s) const {
    return s + halfLength() >= entry_s && s - halfLength() <= exit_s;
  }
};

std::string vehicleContext(const SimScene& scene, const ScriptedVehicle& sv) {
  return "scene '" + scene.name + "': vehicle " + std::to_string(sv.id);
}

DriverParams varied(const DriverParams& p, double variation, std::uint64_t seed, AgentId id) {
  RandomStream rs(seed, RandomPurpose::Initialise, 0, static_cast<std::uint32_t>(id), kDriverStream);
  auto f = [&](double x) {
    const double z = std::clamp(rs.normal(), -2.0, 2.0);
    return x * std::max(0.05, 1.0 + variation * z);
  };
  DriverParams q;
  q.desired_speed_mps = f(p.desired_speed_mps);
  q.max_accel_mps2 = f(p.max_accel_mps2);
  q.comfort_decel_mps2 = f(p.comfort_decel_mps2);
  q.lat_accel_max_mps2 = f(p.lat_accel_max_mps2);
  q.min_gap_m = f(p.min_gap_m);
  q.reaction_time_s = f(p.reaction_time_s);
  q.critical_gap_s = f(p.critical_gap_s);
  return q;
}

void checkDriver(const DriverParams& p, const std::string& ctx) {
  auto positive = [&](double x, const char* what) {
    if (!(std::isfinite(x) && x > 0.0)) throw InputError(ctx + ": " + what + " must be a positive number");
  };
  positive(p.desired_speed_mps, "desired_speed_mps");
  positive(p.max_accel_mps2, "max_accel_mps2");
  positive(p.comfort_decel_mps2, "comfort_decel_mps2");
  positive(p.lat_accel_max_mps2, "lat_accel_max_mps2");
  if (!(std::isfinite(p.min_gap_m) && p.min_gap_m >= 0.0)) throw InputError(ctx + ": min_gap_m must be >= 0");
  if (!(std::isfinite(p.reaction_time_s) && p.reaction_time_s >= 0.0))
    throw InputError(ctx + ": reaction_time_s must be >= 0");
  if (!(std::isfinite(p.critical_gap_s) && p.critical_gap_s >= 0.0))
    throw InputError(ctx + ": critical_gap_s must be >= 0");
}

/// Curve speed along the route, from a curvature smoothed so that lane joints do not matter.
std::vector<double> curveSpeedProfile(const Route& route, double lat_accel_mps2) {
  const double len = route.length();
  const auto n = static_cast<std::size_t>(std::floor(len / kCurveStep_m)) + 1;
  std::vector<double> kappa(n), mean(n), peak(n), out(n);
  for (std::size_t k = 0; k < n; ++k) kappa[k] = std::abs(route.curvatureAt(static_cast<double>(k) * kCurveStep_m));
  const auto w = static_cast<std::ptrdiff_t>(std::lround(kCurveWindow_m / kCurveStep_m));
  const auto ni = static_cast<std::ptrdiff_t>(n);
  auto window = [&](std::ptrdiff_t k) {
    return std::pair<std::size_t, std::size_t>{static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, k - w)),
                                               static_cast<std::size_t>(std::min(ni - 1, k + w))};
  };
  for (std::ptrdiff_t k = 0; k < ni; ++k) {
    const auto [a, b] = window(k);
    double sum = 0.0;
    for (std::size_t i = a; i <= b; ++i) sum += kappa[i];
    mean[static_cast<std::size_t>(k)] = sum / static_cast<double>(b - a + 1);
  }
  for (std::ptrdiff_t k = 0; k < ni; ++k) {
    const auto [a, b] = window(k);
    peak[static_cast<std::size_t>(k)] = *std::max_element(mean.begin() + static_cast<std::ptrdiff_t>(a),
                                                          mean.begin() + static_cast<std::ptrdiff_t>(b) + 1);
  }
  for (std::size_t k = 0; k < n; ++k) out[k] = peak[k] < kStraight_1pm ? kInf : std::sqrt(lat_accel_mps2 / peak[k]);
  return out;
}

/// Largest speed at the end of the step from which the vehicle can still stop within gap_m of its
/// current position at deceleration b (exact for the trapezoid integration used here).
double stopBound(double gap_m, double v, double b, double dt) {
  const double disc = b * b * dt * dt + 8.0 * b * gap_m - 4.0 * b * dt * v;
  if (disc <= 0.0) return 0.0;
  return std::max(0.0, 0.5 * (-b * dt + std::sqrt(disc)));
}

/// Gipps' safe speed behind a leader gap_m (beyond the minimum gap) ahead driving at v_lead.
double gippsBound(double gap_m, double v, double v_lead, double b, double tau, double b_hat) {
  const double arg = b * b * tau * tau + b * (2.0 * gap_m - v * tau + v_lead * v_lead / b_hat);
  if (arg <= 0.0) return 0.0;
  return std::max(0.0, -b * tau + std::sqrt(arg));
}

bool canStop(double gap_m, double v, double b_max) {
  if (v < 0.05) return true;
  return gap_m > 0.0 && v * v / (2.0 * gap_m) <= b_max;
}

class Simulation {
 public:
  Simulation(const Map& map, const SimScene& scene) : map_(map), scene_(scene) {
    if (!(std::isfinite(scene.dt_s) && scene.dt_s > 0.0))
      throw InputError("scene '" + scene.name + "': dt_s must be a positive number");
    if (!(std::isfinite(scene.duration_s) && scene.duration_s >= 0.0))
      throw InputError("scene '" + scene.name + "': duration_s must be >= 0");
    if (!(std::isfinite(scene.driver_variation) && scene.driver_variation >= 0.0))
      throw InputError("scene '" + scene.name + "': driver_variation must be >= 0");
    vehicles_.reserve(scene.vehicles.size());
    for (const ScriptedVehicle& sv : scene.vehicles) addVehicle(sv);
    relateAll();
  }

  SimResult run() {
    const double dt = scene_.dt_s;
    const auto steps = static_cast<std::size_t>(std::llround(std::floor(scene_.duration_s / dt + 1e-9)));
    for (std::size_t k = 0; k <= steps; ++k) {
      const double t = static_cast<double>(k) * dt;
      for (Vehicle& veh : vehicles_)
        if (veh.presence == Presence::NotYet && veh.script->start_time_s <= t + 1e-9) activate(veh);
      for (Vehicle& veh : vehicles_)
        if (veh.presence == Presence::Driving) record(veh, t);
      if (k == steps) break;
      for (std::size_t i = 0; i < vehicles_.size(); ++i)
        if (vehicles_[i].presence == Presence::Driving) decide(i, t);
      std::vector<std::pair<double, double>> next(vehicles_.size());
      for (std::size_t i = 0; i < vehicles_.size(); ++i)
        if (vehicles_[i].presence == Presence::Driving) next[i] = advance(i);
      for (std::size_t i = 0; i < vehicles_.size(); ++i) {
        Vehicle& veh = vehicles_[i];
        if (veh.presence != Presence::Driving) continue;
        veh.s = next[i].first;
        veh.v = next[i].second;
        if (veh.s >= veh.route.length()) veh.presence = Presence::Left;
      }
    }
    return result();
  }

 private:
  void addVehicle(const ScriptedVehicle& sv) {
    const std::string ctx = vehicleContext(scene_, sv);
    for (const Vehicle& other : vehicles_)
      if (other.script->id == sv.id) throw InputError(ctx + ": the id is used twice");
    if (sv.route.empty()) throw InputError(ctx + ": the route has no lanes");
    std::vector<LaneIndex> lanes;
    for (LaneId id : sv.route) {
      const auto idx = map_.find(id);
      if (!idx) throw InputError(ctx + ": lane " + std::to_string(id) + " is not a lane of " + map_.source());
      lanes.push_back(*idx);
    }
    Vehicle veh;
    veh.script = &sv;
    try {
      veh.route = makeRoute(map_, lanes);
    } catch (const InputError& e) {
      throw InputError(ctx + ": " + e.what());
    }
    if (!(std::isfinite(sv.start_s_m) && sv.start_s_m >= 0.0 && sv.start_s_m < veh.route.length()))
      throw InputError(ctx + ": start_s_m " + std::to_string(sv.start_s_m) + " is not on its route (length " +
                       std::to_string(veh.route.length()) + " m)");
    if (!(std::isfinite(sv.start_time_s) && std::isfinite(sv.initial_speed_mps) && sv.initial_speed_mps >= 0.0))
      throw InputError(ctx + ": start time and initial speed must be finite, the speed >= 0");
    if (!(sv.length_m > 0.0 && sv.width_m > 0.0)) throw InputError(ctx + ": length and width must be positive");
    checkDriver(sv.driver, ctx);
    veh.p = varied(sv.driver, scene_.driver_variation, scene_.seed, sv.id);
    veh.curve_speed = curveSpeedProfile(veh.route, veh.p.lat_accel_max_mps2);
    vehicles_.push_back(std::move(veh));
  }

  /// Conflict areas of every pair, and the yield points they belong to.
  void relateAll() {
    for (std::size_t i = 0; i < vehicles_.size(); ++i)
      for (std::size_t j = i + 1; j < vehicles_.size(); ++j) {
        const RouteRelation rel = relateRoutes(map_, vehicles_[i].route, vehicles_[j].route);
        for (const ConflictArea& c : rel.conflicts) {
          Conflict a, b;
          a.other = j;
          b.other = i;
          a.entry_s = b.other_entry_s = c.a_entry_s_m;
          a.exit_s = b.other_exit_s = c.a_exit_s_m;
          b.entry_s = a.other_entry_s = c.b_entry_s_m;
          b.exit_s = a.other_exit_s = c.b_exit_s_m;
          a.right = c.priority == ConflictPriority::A ? Right::Mine
                    : c.priority == ConflictPriority::B ? Right::Theirs : Right::Negotiated;
          b.right = c.priority == ConflictPriority::B ? Right::Mine
                    : c.priority == ConflictPriority::A ? Right::Theirs : Right::Negotiated;
          a.other_conflict = vehicles_[j].conflicts.size();
          b.other_conflict = vehicles_[i].conflicts.size();
          vehicles_[i].conflicts.push_back(a);
          vehicles_[j].conflicts.push_back(b);
        }
      }
    for (Vehicle& veh : vehicles_) buildYieldPoints(veh);
  }

  void buildYieldPoints(Vehicle& veh) const {
    const double half = veh.halfLength();
    std::vector<YieldPoint> pts;
    auto pointAt = [&](double stop_s, bool must_stop) -> std::size_t {
      for (std::size_t k = 0; k < pts.size(); ++k)
        if (std::abs(pts[k].stop_s - stop_s) < 1e-6) {
          pts[k].must_stop = pts[k].must_stop || must_stop;
          return k;
        }
      YieldPoint y;
      y.stop_s = stop_s;
      y.must_stop = must_stop;
      pts.push_back(y);
      return pts.size() - 1;
    };
    for (const RouteStop& st : veh.route.stops)
      if (st.must_stop) pointAt(st.s_m - half, true);
    std::vector<std::size_t> point_of(veh.conflicts.size(), static_cast<std::size_t>(-1));
    for (std::size_t c = 0; c < veh.conflicts.size(); ++c) {
      const Conflict& cf = veh.conflicts[c];
      if (cf.right == Right::Mine) continue;
      const RouteStop* line = nullptr;
      for (const RouteStop& st : veh.route.stops)
        if (st.s_m <= cf.entry_s + 1e-6 && st.s_m >= cf.entry_s - kStopReach_m) line = &st;
      point_of[c] = line ? pointAt(line->s_m - half, line->must_stop)
                         : pointAt(cf.entry_s - half - kVirtualLine_m, false);
    }
    // Sort by position and re-index the conflicts' references.
    std::vector<std::size_t> order(pts.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return pts[a].stop_s < pts[b].stop_s; });
    std::vector<int> rank(pts.size());
    for (std::size_t k = 0; k < order.size(); ++k) rank[order[k]] = static_cast<int>(k);
    veh.yields.clear();
    for (std::size_t k : order) veh.yields.push_back(pts[k]);
    for (std::size_t c = 0; c < veh.conflicts.size(); ++c)
      if (point_of[c] != static_cast<std::size_t>(-1)) {
        const int y = rank[point_of[c]];
        veh.conflicts[c].yield_point = y;
        veh.yields[static_cast<std::size_t>(y)].conflicts.push_back(c);
      }
  }

  void activate(Vehicle& veh) {
    veh.presence = Presence::Driving;
    veh.s = veh.script->start_s_m;
    veh.v = veh.script->initial_speed_mps;
    // A vehicle placed beyond a yield point has already passed it.
    for (YieldPoint& y : veh.yields)
      if (y.stop_s < veh.s - 1e-6) y.committed = true;
  }

  void record(Vehicle& veh, double t) {
    const Polyline& path = veh.route.path;
    const Vec2 p = path.pointAt(veh.s);
    const Vec2 a = path.pointAt(std::max(0.0, veh.s - kHeadingChord_m));
    const Vec2 b = path.pointAt(std::min(path.length(), veh.s + kHeadingChord_m));
    const double theta = std::atan2(b.y() - a.y(), b.x() - a.x());
    veh.points.push_back({t, p.x(), p.y(), theta, veh.v});
    veh.hist_t.push_back(t);
    veh.hist_s.push_back(veh.s);
  }

  YieldPoint* nextYield(Vehicle& veh) {
    for (YieldPoint& y : veh.yields)
      if (!y.committed) return &y;
    return nullptr;
  }

  /// True when vehicle j, as the other party of conflict c of vehicle i, stops i from going.
  bool blocks(std::size_t i, const Conflict& c, const YieldPoint& mine) const {
    const Vehicle& me = vehicles_[i];
    const Vehicle& other = vehicles_[c.other];
    if (other.presence != Presence::Driving) return false;
    const double front = other.s + other.halfLength();
    if (other.s - other.halfLength() > c.other_exit_s) return false;
    if (other.occupies(c.other_entry_s, c.other_exit_s)) return true;
    const double tta = other.v > kNeverArrives_mps ? (c.other_entry_s - front) / other.v : kInf;
    const bool soon = tta <= me.p.critical_gap_s;
    if (c.right == Right::Theirs) return soon;
    const Conflict& theirs = other.conflicts[c.other_conflict];
    if (theirs.yield_point < 0) return soon;
    const YieldPoint& yp = other.yields[static_cast<std::size_t>(theirs.yield_point)];
    if (yp.committed) return soon;
    if (yp.waiting_since < mine.waiting_since) return true;
    return yp.waiting_since == mine.waiting_since && yp.waiting_since < kInf && c.other < i;
  }

  void decide(std::size_t i, double t) {
    Vehicle& veh = vehicles_[i];
    YieldPoint* yp = nextYield(veh);
    if (!yp) return;
    const double dist = yp->stop_s - veh.s;
    if (dist > kDecisionZone_m) return;
    const bool standing = veh.v <= kStandingSpeed_mps;
    if (standing && yp->waiting_since == kInf) yp->waiting_since = t;
    if (yp->must_stop) {
      if (standing && dist < 0.5) yp->held_s += scene_.dt_s;
      if (yp->held_s < kMustStopHold_s - 1e-9) return;
    }
    for (std::size_t c : yp->conflicts)
      if (blocks(i, veh.conflicts[c], *yp)) return;
    yp->committed = true;
  }

  /// The vehicle ahead on the same lanes: (bumper-to-bumper gap, its speed).
  std::optional<std::pair<double, double>> leaderOf(std::size_t i) const {
    const Vehicle& me = vehicles_[i];
    const std::size_t my_lane = me.route.laneAt(me.s);
    auto mapOnto = [&](const Vehicle& from, double s_from) -> std::optional<double> {
      const double sc = std::clamp(s_from, 0.0, from.route.length());
      const std::size_t k = from.route.laneAt(sc);
      const LaneIndex lane = from.route.lanes[k];
      const double off = sc - from.route.lane_start_s_m[k];
      for (std::size_t m = my_lane; m < me.route.lanes.size(); ++m)
        if (me.route.lanes[m] == lane) return me.route.lane_start_s_m[m] + off;
      return std::nullopt;
    };
    std::optional<std::pair<double, double>> best;
    for (std::size_t j = 0; j < vehicles_.size(); ++j) {
      const Vehicle& other = vehicles_[j];
      if (j == i || other.presence != Presence::Driving) continue;
      std::optional<double> centre = mapOnto(other, other.s);
      if (!centre) {
        if (auto r = mapOnto(other, other.s - other.halfLength())) centre = *r + other.halfLength();
        else if (auto f = mapOnto(other, other.s + other.halfLength())) centre = *f - other.halfLength();
      }
      if (!centre || *centre <= me.s) continue;
      const double gap = *centre - other.halfLength() - (me.s + me.halfLength());
      if (!best || gap < best->first) best = std::pair<double, double>{gap, other.v};
    }
    return best;
  }

  bool isLeader(std::size_t i, std::size_t j) const {
    const Vehicle& me = vehicles_[i];
    const Vehicle& other = vehicles_[j];
    const std::size_t my_lane = me.route.laneAt(me.s);
    for (double s : {other.s - other.halfLength(), other.s, other.s + other.halfLength()}) {
      const LaneIndex lane = other.route.lanes[other.route.laneAt(std::clamp(s, 0.0, other.route.length()))];
      for (std::size_t m = my_lane; m < me.route.lanes.size(); ++m)
        if (me.route.lanes[m] == lane) return true;
    }
    return false;
  }

  /// New (s, v) of vehicle i after one step.
  std::pair<double, double> advance(std::size_t i) {
    Vehicle& veh = vehicles_[i];
    const DriverParams& p = veh.p;
    const double dt = scene_.dt_s, v = veh.v, s = veh.s;
    const double b = p.comfort_decel_mps2, b_max = kMaxBrakeFactor * b;

    const double a_free = std::clamp(p.max_accel_mps2 * 2.0 * (p.desired_speed_mps - v) / p.desired_speed_mps,
                                     -b, p.max_accel_mps2);
    double v1 = v + a_free * dt;

    const double look = v * v / (2.0 * b) + v * dt + 2.0;
    const auto k0 = static_cast<std::size_t>(std::floor(s / kCurveStep_m));
    for (std::size_t k = k0; k < veh.curve_speed.size(); ++k) {
      const double sk = static_cast<double>(k) * kCurveStep_m;
      if (sk > s + look) break;
      const double vc = veh.curve_speed[k];
      if (vc == kInf) continue;
      v1 = std::min(v1, std::sqrt(vc * vc + 2.0 * b * std::max(0.0, sk - s - v * dt)));
    }

    double stop_at = kInf;
    if (auto lead = leaderOf(i)) {
      // Behind a standing leader Gipps' speed only creeps towards the minimum gap (its reaction
      // term never vanishes); a driver closes up and stops there.
      const double behind = s + lead->first - p.min_gap_m;
      if (lead->second < kStandingLeader_mps && canStop(behind - s, v, b_max)) stop_at = behind;
      else v1 = std::min(v1, gippsBound(lead->first - p.min_gap_m, v, lead->second, b, p.reaction_time_s,
                                        kLeaderBrakeFactor * b));
    }
    if (YieldPoint* yp = nextYield(veh)) {
      if (canStop(yp->stop_s - s, v, b_max)) stop_at = std::min(stop_at, yp->stop_s);
      else yp->committed = true;
    }
    for (const Conflict& c : veh.conflicts) {
      const Vehicle& other = vehicles_[c.other];
      if (other.presence != Presence::Driving) continue;
      if (!other.occupies(c.other_entry_s, c.other_exit_s) || s + veh.halfLength() >= c.entry_s ||
          isLeader(i, c.other))
        continue;
      const double point = c.entry_s - veh.halfLength() - kCourtesyMargin_m;
      if (point < stop_at && canStop(point - s, v, b_max)) stop_at = point;
    }
    if (stop_at < kInf) v1 = std::min(v1, stopBound(stop_at - s, v, b, dt));

    const double a = std::clamp((std::max(0.0, v1) - v) / dt, -b_max, p.max_accel_mps2);
    double v_new = v + a * dt;
    double travel;
    if (v_new < 0.0) {
      travel = 0.5 * v * (v / -a);  // stands still within the step
      v_new = 0.0;
    } else {
      travel = 0.5 * (v + v_new) * dt;
    }
    double s_new = s + travel;
    if (stop_at < kInf && s <= stop_at) s_new = std::min(s_new, stop_at);
    return {s_new, v_new};
  }

  /// First time the vehicle's front reached arc length s_m (interpolated), if it did.
  std::optional<double> frontTime(const Vehicle& veh, double s_m) const {
    const double half = veh.halfLength();
    for (std::size_t k = 0; k < veh.hist_s.size(); ++k) {
      if (veh.hist_s[k] + half < s_m) continue;
      if (k == 0) return veh.hist_t[0];
      const double f0 = veh.hist_s[k - 1] + half, f1 = veh.hist_s[k] + half;
      const double u = f1 > f0 ? (s_m - f0) / (f1 - f0) : 1.0;
      return veh.hist_t[k - 1] + u * (veh.hist_t[k] - veh.hist_t[k - 1]);
    }
    // It may have left the scene in the step after its last record.
    if (veh.presence == Presence::Left && !veh.hist_t.empty()) return veh.hist_t.back() + scene_.dt_s;
    return std::nullopt;
  }

  SimResult result() {
    SimResult out;
    out.scene = scene_;
    out.tracks.resize(vehicles_.size());
    for (std::size_t i = 0; i < vehicles_.size(); ++i) {
      const Vehicle& veh = vehicles_[i];
      SimTrack& tr = out.tracks[i];
      tr.id = veh.script->id;
      tr.route = veh.script->route;
      tr.points = veh.points;
      tr.length_m = veh.script->length_m;
      tr.width_m = veh.script->width_m;
    }
    // One order per pair, from the first area along the lower index's route that either entered.
    for (std::size_t i = 0; i < vehicles_.size(); ++i)
      for (std::size_t j = i + 1; j < vehicles_.size(); ++j)
        for (const Conflict& c : vehicles_[i].conflicts) {
          if (c.other != j) continue;
          const auto ti = frontTime(vehicles_[i], c.entry_s);
          const auto tj = frontTime(vehicles_[j], c.other_entry_s);
          if (!ti && !tj) continue;
          const bool i_first = ti && (!tj || *ti <= *tj);
          out.tracks[i].passing_orders.push_back({out.tracks[j].id, i_first});
          out.tracks[j].passing_orders.push_back({out.tracks[i].id, !i_first});
          break;
        }
    return out;
  }

  const Map& map_;
  const SimScene& scene_;
  std::vector<Vehicle> vehicles_;
};

}  // namespace

SimResult simulate(const Map& map, const SimScene& scene) { return Simulation(map, scene).run(); }

std::vector<Measurement> measurementsAt(const SimResult& result, double t_s, const StateSigma& noise) {
  const double dt = result.scene.dt_s;
  std::vector<Measurement> out;
  const long long step = std::llround(t_s / dt);
  for (const SimTrack& tr : result.tracks) {
    const auto it = std::lower_bound(tr.points.begin(), tr.points.end(), t_s - 0.5 * dt - 1e-9,
                                     [](const TrajectoryPoint& p, double t) { return p.t_s < t; });
    if (it == tr.points.end() || std::abs(it->t_s - t_s) > 0.5 * dt + 1e-9) continue;
    RandomStream rs(result.scene.seed, RandomPurpose::Rollout, static_cast<std::uint64_t>(step),
                    static_cast<std::uint32_t>(tr.id), kNoiseStream);
    Measurement m;
    m.id = tr.id;
    // Always four draws, so that a zero sigma does not shift the other fields' noise.
    m.x = it->x + noise.x_m * rs.normal();
    m.y = it->y + noise.y_m * rs.normal();
    m.theta = wrapAngle(it->theta + noise.theta_rad * rs.normal());
    m.v = std::max(0.0, it->v + noise.v_mps * rs.normal());
    m.length_m = tr.length_m;
    m.width_m = tr.width_m;
    out.push_back(m);
  }
  return out;
}

}  // namespace interplay
