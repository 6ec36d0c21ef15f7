// A simulation written as a recording: the INTERACTION vehicle-track CSV and the sidecar JSON with
// the true routes and passing orders.

#include "interplay/sim/simulator.hpp"

#include "interplay/error.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

namespace interplay {

void writeInteractionCsv(const SimResult& result, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw InputError(path + ": cannot open for writing");
  const double dt = result.scene.dt_s;
  bool ok = std::fputs("track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n", f) >= 0;
  for (const SimTrack& tr : result.tracks)
    for (const TrajectoryPoint& p : tr.points) {
      if (!ok) break;
      ok = std::fprintf(f, "%lld,%lld,%lld,car,%.3f,%.3f,%.3f,%.3f,%.4f,%.2f,%.2f\n", static_cast<long long>(tr.id),
                        std::llround(p.t_s / dt) + 1, std::llround(p.t_s * 1000.0), p.x, p.y,
                        p.v * std::cos(p.theta), p.v * std::sin(p.theta), p.theta, tr.length_m, tr.width_m) > 0;
    }
  ok = std::fclose(f) == 0 && ok;
  if (!ok) throw InputError(path + ": writing failed");
}

void writeSidecarJson(const SimResult& result, const std::string& path) {
  nlohmann::json j;
  j["scene"] = result.scene.name;
  j["map"] = result.scene.map;
  j["subject"] = result.scene.subject;
  j["tracks"] = nlohmann::json::array();
  for (const SimTrack& tr : result.tracks) {
    nlohmann::json orders = nlohmann::json::array();
    for (const PassingOrder& o : tr.passing_orders)
      orders.push_back({{"other", o.other}, {"passes", o.before ? "before" : "after"}});
    j["tracks"].push_back({{"track_id", tr.id}, {"route", tr.route}, {"passing_orders", orders}});
  }
  std::ofstream f(path);
  if (!f) throw InputError(path + ": cannot open for writing");
  f << j.dump(2) << '\n';
  f.close();
  if (!f) throw InputError(path + ": writing failed");
}

}  // namespace interplay
