// The scene filter's route hypotheses: the search from the matched lanes, continuation by s_r,
// rejuvenation, and the scene tables built from them (scene_filter_impl.hpp).

#include "scene_filter_impl.hpp"

#include "interplay/filter/scene_tables_build.hpp"
#include "interplay/routing/route_search.hpp"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <map>

namespace interplay {

namespace {

constexpr double kHistory_m = 60.0;     // lanes driven this far behind an agent are dropped from its routes

}  // namespace

LaneMatchOptions SceneFilter::Impl::matchOptions() const {
  LaneMatchOptions o;
  o.max_heading_error_rad = cfg.lane_match_heading_rad;
  o.lateral_margin_m = cfg.lane_match_margin_m;
  return o;
}

std::vector<Route> SceneFilter::Impl::searchFor(const Measurement& z, std::vector<LaneMatch>& matches) const {
  matches = matchLanes(*map, {z.x, z.y}, z.theta, matchOptions());
  if (matches.empty()) return {};
  RouteSearchOptions opt;
  opt.horizon_m = cfg.route_horizon_m;
  opt.max_routes = 512;
  RouteSet rs = searchRoutes(*map, matches, opt);
  if (rs.routes.size() > 0xfffe) rs.routes.resize(0xfffe);
  return std::move(rs.routes);
}

// New route hypotheses are searched when the agent reaches a lane the last search did not start
// from, or when its routes reach less than half the horizon ahead of it (unless they end the map).
bool SceneFilter::Impl::needsNewRoutes(const AgentTrack& a, const std::vector<LaneMatch>& matches) const {
  if (matches.empty()) return a.on_map;
  if (!a.on_map || a.routes.empty()) return true;
  const LaneMatch& best = matches.front();
  if (std::find(a.search_lanes.begin(), a.search_lanes.end(), best.lane) == a.search_lanes.end()) return true;
  for (const Route& r : a.routes) {
    const auto it = std::find(r.lanes.begin(), r.lanes.end(), best.lane);
    if (it == r.lanes.end()) continue;
    const double here = r.lane_start_s_m[static_cast<std::size_t>(it - r.lanes.begin())] + best.s_m;
    if (r.length() - here < 0.5 * cfg.route_horizon_m && !map->lane(r.lanes.back()).successors.empty()) return true;
  }
  return false;
}

// Particle route continuation (s_r): each particle's route goes to a uniformly drawn successor.
// A successor keeps the lanes its predecessor already drove (up to kHistory_m behind the agent),
// so a route hypothesis keeps its identity, and its probability its meaning, across junctions.
void SceneFilter::Impl::continueRoutes(AgentTrack& a, std::vector<Route> next) {
  const std::size_t slot = a.slot;
  std::vector<Route> merged;
  std::map<std::vector<LaneIndex>, std::uint16_t> index_of;
  auto entry = [&](std::vector<LaneIndex> lanes, double start_s) {
    auto it = index_of.find(lanes);
    if (it != index_of.end()) return it->second;
    const auto id = static_cast<std::uint16_t>(merged.size());
    index_of.emplace(lanes, id);
    merged.push_back(makeRoute(*map, std::move(lanes), start_s));
    return id;
  };
  std::vector<std::vector<std::uint16_t>> cand(a.routes.size());
  std::vector<std::vector<double>> offset(a.routes.size());
  std::vector<bool> covered(next.size(), false);
  for (std::size_t k = 0; k < a.routes.size(); ++k)
    for (std::size_t m = 0; m < next.size(); ++m) {
      if (!routeContinues(next[m], a.routes[k])) continue;
      const Route& old = a.routes[k];
      const auto pos = static_cast<std::size_t>(std::find(old.lanes.begin(), old.lanes.end(), next[m].lanes.front()) -
                                                old.lanes.begin());
      const double here = old.lane_start_s_m[pos] + next[m].start_s_m;
      std::size_t trim = 0;
      while (trim < pos && old.lane_start_s_m[trim + 1] < here - kHistory_m) ++trim;
      std::vector<LaneIndex> lanes(old.lanes.begin() + static_cast<std::ptrdiff_t>(trim),
                                   old.lanes.begin() + static_cast<std::ptrdiff_t>(pos));
      lanes.insert(lanes.end(), next[m].lanes.begin(), next[m].lanes.end());
      const double shift = old.lane_start_s_m[trim];
      cand[k].push_back(entry(std::move(lanes), here - shift));
      offset[k].push_back(shift);
      covered[m] = true;
    }
  for (std::size_t m = 0; m < next.size(); ++m)
    if (!covered[m]) entry(next[m].lanes, next[m].start_s_m);
  std::size_t resets = 0;
  for (std::size_t n = 0; n < N(); ++n) {
    const std::size_t idx = store.at(slot, n);
    RandomStream rng(cfg.seed, RandomPurpose::Hypotheses, step, static_cast<std::uint32_t>(slot), static_cast<std::uint32_t>(n));
    const std::uint16_t k = store.route[idx];
    if (merged.empty()) {
      store.route[idx] = ParticleStore::kNoRoute;
      continue;
    }
    if (k != ParticleStore::kNoRoute && k < cand.size() && !cand[k].empty()) {
      const std::uint32_t pick = rng.below(static_cast<std::uint32_t>(cand[k].size()));
      store.route[idx] = cand[k][pick];
      store.route_s[idx] -= offset[k][pick];
      continue;
    }
    if (k != ParticleStore::kNoRoute) ++resets;
    const auto m = static_cast<std::uint16_t>(rng.below(static_cast<std::uint32_t>(merged.size())));
    store.route[idx] = m;
    store.route_s[idx] = merged[m].path.project({store.x[idx], store.y[idx]}).s_m;
  }
  diag.route_resets += resets;
  a.routes = std::move(merged);
  a.routes_version = next_routes_version++;
  a.on_map = !a.routes.empty();
}

void SceneFilter::Impl::continue_routes_from(AgentTrack& a) {
  std::vector<LaneMatch> matches;
  std::vector<Route> next = searchFor(a.z, matches);
  const bool was_on = a.on_map;
  a.search_lanes.clear();
  for (const Route& r : next) a.search_lanes.push_back(r.lanes.front());
  continueRoutes(a, std::move(next));
  if (was_on && !a.on_map) diag.notes.push_back(idText(a.id) + " left the map; tracked without routes");
  if (!was_on && a.on_map) diag.notes.push_back(idText(a.id) + " is on a lane again; routes drawn anew");
}

// Route rejuvenation: each measured agent's route in each particle is redrawn uniformly from its
// hypotheses with probability route_switch_probability, so that a route hypothesis the particles
// lost can come back when the evidence turns (off by default: the paper keeps routes fixed).
void SceneFilter::Impl::switchRoutes(double t_s) {
  const double p = cfg.route_switch_probability;
  if (p <= 0.0) return;
  for (const AgentTrack& a : agents) {
    if (a.last_seen_s != t_s || a.routes.size() < 2) continue;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, N(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t n = r.begin(); n != r.end(); ++n) {
        RandomStream rng(cfg.seed, RandomPurpose::RouteSwitch, step, static_cast<std::uint32_t>(a.slot),
                         static_cast<std::uint32_t>(n));
        if (rng.uniform() >= p) continue;
        const std::size_t idx = store.at(a.slot, n);
        const auto k = static_cast<std::uint16_t>(rng.below(static_cast<std::uint32_t>(a.routes.size())));
        if (k == store.route[idx]) continue;
        store.route[idx] = k;
        store.route_s[idx] = a.routes[k].path.project({store.x[idx], store.y[idx]}).s_m;
      }
    });
  }
}

// The action model looks further ahead than the route hypotheses (l_H): conflicts with an agent
// still far from the junction matter while another waits for it. Each hypothesis is extended by
// its straightest continuation to detail::kTableLookahead_m ahead; arc lengths are unchanged.
//
// The tables (route profiles, pair relations, related-agents lists) only depend on the agents'
// slots, route sets, sizes and whether they are initialised; when none of these changed since
// the last build, the build is skipped (most steps: route sets change only at new lanes).
void SceneFilter::Impl::rebuildTables() {
  std::vector<double> key{static_cast<double>(slot_used.size())};
  for (const AgentTrack& a : agents)
    key.insert(key.end(), {static_cast<double>(a.slot), static_cast<double>(a.routes_version),
                           a.initialised ? 1.0 : 0.0, a.z.length_m});
  if (key == tables_key && tables.agents == slot_used.size()) return;
  tables_key = std::move(key);
  std::vector<detail::SlotRoutes> slots(slot_used.size());
  // Only slots whose route set changed are extended again (versions are never reused; 0 = none),
  // and the cache computes only their profiles and pairs.
  extended.resize(slot_used.size());
  std::vector<std::uint64_t> version(slot_used.size(), 0);
  extended_version.resize(slot_used.size(), 0);
  for (const AgentTrack& a : agents) {
    version[a.slot] = a.routes_version;
    if (extended_version[a.slot] != a.routes_version) {
      extended[a.slot].clear();
      for (const Route& r : a.routes)
        extended[a.slot].push_back(extendRoute(*map, r, r.start_s_m + std::max(detail::kTableLookahead_m, cfg.route_horizon_m)));
    }
    slots[a.slot] = {a.initialised, a.z.length_m, &extended[a.slot]};
  }
  for (std::size_t k = 0; k < slot_used.size(); ++k)
    if (version[k] == 0) extended[k].clear();
  extended_version = std::move(version);
  tables = detail::buildSceneTables(*map, slots, cfg.action, &tables_cache);
}

}  // namespace interplay
