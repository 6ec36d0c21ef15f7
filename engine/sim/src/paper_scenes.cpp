#include "interplay/sim/paper_scenes.hpp"

#include "interplay/error.hpp"

namespace interplay {

namespace {

ScriptedVehicle scripted(AgentId id, std::vector<LaneId> route, double start_s_m, double start_time_s,
                         double speed_mps, DriverParams driver) {
  ScriptedVehicle v;
  v.id = id;
  v.route = std::move(route);
  v.start_s_m = start_s_m;
  v.start_time_s = start_time_s;
  v.initial_speed_mps = speed_mps;
  v.driver = driver;
  return v;
}

DriverParams driver(double desired_speed_mps, double critical_gap_s) {
  DriverParams d;
  d.desired_speed_mps = desired_speed_mps;
  d.critical_gap_s = critical_gap_s;
  return d;
}

}  // namespace

std::vector<std::string> paperSceneNames() { return {"scene1", "scene1b", "scene2", "tjunction", "roundabout"}; }

SimScene paperScene(const std::string& name, std::uint64_t seed) {
  SimScene sc;
  sc.name = name;
  sc.seed = seed;
  sc.subject = 0;
  if (name == "scene1") {
    sc.duration_s = 30.0;
    sc.vehicles = {scripted(0, {11, 114, 42}, 30.0, 0.0, 8.0, driver(8.0, 12.0)),
                   scripted(1, {41, 142, 22}, 0.0, 7.6, 11.0, driver(11.0, 5.0))};
    sc.description =
        "Paper scene 1 on intersection4 (the east-west road has priority). V0 (subject; a cautious driver, "
        "critical gap 12 s) comes from the south at 8 m/s and turns left [11, 114, 42]; V1 goes straight from the "
        "west [41, 142, 22] at 11 m/s, entering the map at t = 7.6 s. V0 stops at its yield line at about "
        "t = 10 s, V1 passes the conflict area at about t = 17-18 s, then V0 turns left (it stands about 8 s).";
  } else if (name == "scene1b") {
    sc.duration_s = 30.0;
    sc.vehicles = {scripted(0, {11, 114, 42}, 30.0, 0.0, 8.0, driver(8.0, 5.0)),
                   scripted(1, {41, 142, 22}, 0.0, 5.0, 7.0, driver(7.0, 5.0))};
    sc.description =
        "Scene 1 with V0 crossing first: V0 (subject; critical gap 5 s) from the south turns left [11, 114, 42]; "
        "V1 goes straight from the west [41, 142, 22], slower (7 m/s) and in the map from t = 5 s. V0 slows "
        "to look at its yield line, finds the gap long enough and turns left at about t = 10-11 s, without "
        "stopping, well before V1 reaches the junction (about t = 20 s).";
  } else if (name == "scene2") {
    sc.duration_s = 30.0;
    sc.vehicles = {scripted(0, {11, 114, 42}, 18.0, 0.0, 8.0, driver(8.0, 6.0)),
                   scripted(1, {11, 113, 32}, 35.0, 0.0, 8.0, driver(8.0, 10.0)),
                   scripted(2, {21, 124, 42}, 0.0, 6.0, 12.0, driver(12.0, 5.0))};
    sc.description =
        "Paper scene 2 layout on intersection4: V1 (id 1; critical gap 10 s) goes straight north from the "
        "south [11, 113, 32]; V0 (subject) follows it 17 m behind and turns left [11, 114, 42]. V2 crosses "
        "from the east [21, 124, 42] (in the map from t = 6 s, 12 m/s). V1 stops at its yield line at about "
        "t = 9.5 s, V0 stops behind V1 at about t = 12 s; when V2 has passed (about t = 15 s) V1 goes "
        "straight on and V0, after looking at the yield line itself, turns left.";
  } else if (name == "tjunction") {
    sc.map = "tjunction";
    sc.duration_s = 30.0;
    sc.vehicles = {scripted(0, {11, 114, 42}, 30.0, 0.0, 8.0, driver(8.0, 6.0)),
                   scripted(1, {41, 142, 22}, 0.0, 2.0, 12.0, driver(12.0, 5.0)),
                   scripted(2, {21, 124, 42}, 0.0, 5.8, 12.0, driver(12.0, 5.0))};
    sc.description =
        "T-junction: V0 (subject) from the south turns left [11, 114, 42] and gives way to both main-road "
        "vehicles, V1 going straight from the west [41, 142, 22] and V2 going straight from the east "
        "[21, 124, 42] (whose lane V0 merges into). V0 stands at its yield line from about t = 10 s until V2 "
        "has passed (about t = 15-16 s), then turns left behind V2.";
  } else if (name == "roundabout") {
    sc.map = "roundabout";
    sc.duration_s = 30.0;
    sc.vehicles = {scripted(0, {11, 13, 16, 25, 26, 34, 32}, 20.0, 0.0, 8.0, driver(8.0, 5.0)),
                   scripted(1, {41, 43, 46, 15, 16, 24, 22}, 56.0, 0.0, 8.0, driver(8.0, 4.0)),
                   scripted(2, {21, 23, 26, 35, 36, 44, 42}, 30.0, 11.8, 8.0, driver(8.0, 4.0))};
    sc.description =
        "Roundabout: V0 (subject) enters from the south and leaves to the north [11, 13, 16, 25, 26, 34, 32] "
        "and gives way to V1 circulating from the west to the east [41, 43, 46, 15, 16, 24, 22] (V0 stands "
        "at its yield line from about t = 9 s to 11.5 s, then follows V1); V2 entering from the east "
        "[21, 23, 26, 35, 36, 44, 42] (in the map from t = 11.8 s) gives way to V0 circulating past arm 2 "
        "(V2 stands from about t = 19.5 s to 21.5 s).";
  } else {
    std::string known;
    for (const std::string& n : paperSceneNames()) known += (known.empty() ? "" : ", ") + n;
    throw InputError("unknown scene '" + name + "'; expected one of: " + known);
  }
  return sc;
}

}  // namespace interplay
