// The Python module `interplay`: maps, the Engine (numpy arrays in, numpy arrays out), predictions
// and the metrics. A thin layer over engine.hpp; the GIL is released while the engine works.

#include "interplay/engine.hpp"
#include "interplay/error.hpp"
#include "interplay/eval/metrics.hpp"
#include "interplay/map/map_io.hpp"

#include <cmath>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace py = pybind11;
using namespace interplay;

namespace {

// pybind11 holders cannot be pointers to const; the module never hands out a mutable Map API.
using MapPtr = std::shared_ptr<Map>;

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

std::string dtypeText(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

// A float64 array of shape (n, cols) (or (n,) when cols is 0) from any real-valued array; a clear
// TypeError for other dtypes and a ValueError for other shapes.
py::array_t<double, py::array::c_style> realArray(const py::handle& obj, const char* name, py::ssize_t rows,
                                                  py::ssize_t cols, const char* layout) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(std::string(name) + ": expected a numpy array " + layout);
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::type_error(std::string(name) + ": expected a real-valued array " + layout + ", got dtype " + dtypeText(a));
  const bool ok = cols == 0 ? (a.ndim() == 1 && (rows < 0 || a.shape(0) == rows))
                            : (a.ndim() == 2 && a.shape(1) == cols && (rows < 0 || a.shape(0) == rows));
  if (!ok) throw py::value_error(std::string(name) + ": expected shape " + layout + ", got " + shapeText(a));
  return py::array_t<double, py::array::c_style>::ensure(a);
}

py::array_t<std::int64_t, py::array::c_style> idArray(const py::handle& obj) {
  py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error("ids: expected a numpy array of integers, shape (n,)");
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u') throw py::type_error("ids: expected an integer array, got dtype " + dtypeText(a));
  if (a.ndim() != 1) throw py::value_error("ids: expected shape (n,), got " + shapeText(a));
  return py::array_t<std::int64_t, py::array::c_style>::ensure(a);
}

// Truth for the metrics: (T, 5) rows of t, x, y, theta, v.
std::vector<TrajectoryPoint> truthOf(const py::handle& obj) {
  const auto a = realArray(obj, "truth", -1, 5, "(T, 5) = t, x, y, theta, v");
  std::vector<TrajectoryPoint> out(static_cast<std::size_t>(a.shape(0)));
  const double* p = a.data();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {p[5 * i], p[5 * i + 1], p[5 * i + 2], p[5 * i + 3], p[5 * i + 4]};
  return out;
}

template <class T>
py::array_t<T> vectorArray(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::list ordersOf(const std::vector<PassingOrder>& orders) {
  py::list l;
  for (const auto& o : orders) l.append(py::make_tuple(o.other, o.before));
  return l;
}

py::dict intentionDict(const AgentIntention& it) {
  py::dict d;
  d["id"] = it.id;
  d["on_map"] = it.on_map;
  py::list routes;
  std::vector<double> probs;
  for (const auto& r : it.routes) {
    routes.append(vectorArray(r.lanes));
    probs.push_back(r.probability);
  }
  d["routes"] = routes;
  d["route_probabilities"] = vectorArray(probs);
  py::list maneuvers;
  for (const auto& m : it.maneuvers) {
    py::dict md;
    md["orders"] = ordersOf(m.orders);
    md["probability"] = m.probability;
    maneuvers.append(md);
  }
  d["maneuvers"] = maneuvers;
  py::array_t<double> mean(4);
  auto* p = mean.mutable_data();
  p[0] = it.mean_x;
  p[1] = it.mean_y;
  p[2] = it.mean_theta;
  p[3] = it.mean_v;
  d["mean_state"] = mean;
  py::list influences;
  for (const auto& f : it.influences) {
    py::dict fd;
    fd["influence"] = toString(f.influence);
    fd["share"] = f.share;
    fd["mean_accel"] = f.mean_accel_mps2;
    influences.append(fd);
  }
  d["influences"] = influences;
  return d;
}

// Per mode: its variant and, per point, why the action was taken.
py::list explanationsOf(const AgentPrediction& a) {
  py::list modes;
  for (const AgentMode& mode : a.modes) {
    py::list steps;
    for (const ActionExplanation& e : mode.explanation) {
      py::dict sd;
      sd["influence"] = toString(e.influence);
      sd["accel"] = e.accel_mps2;
      sd["bound"] = e.bound_mps2;
      sd["other"] = e.other ? py::object(py::int_(*e.other)) : py::object(py::none());
      sd["at_route_s"] = std::isfinite(e.at_route_s_m) ? py::object(py::float_(e.at_route_s_m)) : py::object(py::none());
      steps.append(sd);
    }
    py::dict md;
    md["variant"] = mode.variant;
    md["steps"] = steps;
    modes.append(md);
  }
  return modes;
}

py::dict diagnosticsDict(const FilterDiagnostics& g) {
  py::dict d;
  d["step"] = g.step;
  d["time_s"] = g.time_s;
  d["agents"] = g.agents;
  d["particles"] = g.particles;
  d["ess"] = g.ess;
  d["reinjected"] = g.reinjected;
  d["agent_reinitialisations"] = g.agent_reinitialisations;
  d["weight_collapses"] = g.weight_collapses;
  d["route_resets"] = g.route_resets;
  d["fallback_agents"] = g.fallback_agents;
  d["fallback_total"] = g.fallback_total;
  d["fallback_promotions"] = g.fallback_promotions;
  d["steps_without_update"] = g.steps_without_update;
  d["tracks_resumed"] = g.tracks_resumed;
  d["duplicates_dropped"] = g.duplicates_dropped;
  d["resampling_blocks"] = g.resampling_blocks;
  d["largest_block_agents"] = g.largest_block_agents;
  d["ms_hypotheses"] = g.ms_hypotheses;
  d["ms_propagate"] = g.ms_propagate;
  d["ms_weight"] = g.ms_weight;
  d["ms_resample"] = g.ms_resample;
  d["ms_total"] = g.ms_total;
  py::list evidence;
  for (const RouteEvidence& e : g.route_evidence) {
    py::dict ed;
    ed["id"] = e.id;
    ed["block_agents"] = e.block_agents;
    ed["prior"] = vectorArray(e.prior);
    ed["own"] = vectorArray(e.own);
    ed["block"] = vectorArray(e.block);
    evidence.append(ed);
  }
  d["route_evidence"] = evidence;
  d["notes"] = g.notes;
  return d;
}

const AgentPrediction& agentOf(const ScenePrediction& p, AgentId id) {
  const AgentPrediction* a = p.agent(id);
  if (a == nullptr) throw InputError("prediction: agent " + std::to_string(id) + " is not in the prediction");
  return *a;
}

// (M, H, 5) points t, x, y, theta, v of every mode of one agent, and (M,) probabilities, (M, H)
// sigmas. All modes of a scene prediction have the same number of points.
py::tuple modeArrays(const AgentPrediction& a) {
  const std::size_t M = a.modes.size();
  const std::size_t H = M == 0 ? 0 : a.modes.front().points.size();
  py::array_t<double> pts({static_cast<py::ssize_t>(M), static_cast<py::ssize_t>(H), py::ssize_t{5}});
  py::array_t<double> sig({static_cast<py::ssize_t>(M), static_cast<py::ssize_t>(H)});
  py::array_t<double> prob(static_cast<py::ssize_t>(M));
  auto P = pts.mutable_unchecked<3>();
  auto S = sig.mutable_unchecked<2>();
  auto W = prob.mutable_unchecked<1>();
  for (std::size_t m = 0; m < M; ++m) {
    const AgentMode& mode = a.modes[m];
    if (mode.points.size() != H) throw Error("prediction: modes of agent " + std::to_string(a.id) + " differ in length");
    W(m) = mode.probability;
    for (std::size_t k = 0; k < H; ++k) {
      const TrajectoryPoint& q = mode.points[k];
      P(m, k, 0) = q.t_s;
      P(m, k, 1) = q.x;
      P(m, k, 2) = q.y;
      P(m, k, 3) = q.theta;
      P(m, k, 4) = q.v;
      S(m, k) = k < mode.sigma_m.size() ? mode.sigma_m[k] : 0.0;
    }
  }
  return py::make_tuple(prob, pts, sig);
}

py::object optionalFloat(const std::optional<double>& v) {
  if (v) return py::float_(*v);
  return py::none();
}

EngineOptions engineOptions(const std::string& config, const std::string& config_file, int threads,
                            double time_budget_ms, std::size_t min_particles, const std::string& model) {
  EngineOptions o;
  o.model = model;
  o.config_json = config;
  o.config_file = config_file;
  o.threads = threads;
  o.time_budget_ms = time_budget_ms;
  o.min_particles = min_particles;
  return o;
}

std::string configText(const py::object& config) {
  if (config.is_none()) return {};
  if (py::isinstance<py::str>(config)) return config.cast<std::string>();
  if (py::isinstance<py::dict>(config)) return py::module_::import("json").attr("dumps")(config).cast<std::string>();
  throw py::type_error("config: expected a JSON string, a dict or None");
}

}  // namespace

PYBIND11_MODULE(interplay, m) {
  m.doc() = "interplay: interaction-aware probabilistic behaviour prediction (scene particle filter). "
            "Units: m, rad (CCW from +x), m/s, s; positions in the map's frame.";
  m.attr("__version__") = version();

  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<InputError> input_error(m, "InputError", error.ptr());
  static py::exception<MapError> map_error(m, "MapError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const MapError& e) {
      PyErr_SetString(map_error.ptr(), e.what());
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  py::class_<Map, MapPtr>(m, "Map", "An immutable lane map (load it with load_map).")
      .def_property_readonly("source", &Map::source)
      .def("__len__", &Map::size)
      .def("lane_ids", [](const Map& map) {
        std::vector<LaneId> ids;
        for (const Lane& l : map.lanes()) ids.push_back(l.id);
        return vectorArray(ids);
      }, "Source ids of every lane, (n,) int64.")
      .def("centerline", [](const Map& map, LaneId id) {
        const auto index = map.find(id);
        if (!index) throw InputError("Map: no lane with id " + std::to_string(id));
        const auto& pts = map.lane(*index).centerline.points();
        py::array_t<double> a({static_cast<py::ssize_t>(pts.size()), py::ssize_t{2}});
        auto A = a.mutable_unchecked<2>();
        for (std::size_t i = 0; i < pts.size(); ++i) {
          A(i, 0) = pts[i].x();
          A(i, 1) = pts[i].y();
        }
        return a;
      }, py::arg("lane_id"), "Centreline of one lane, (n, 2) float64 in metres.")
      .def_property_readonly("warnings", [](const Map& map) { return map.diagnostics().warnings; })
      .def("__repr__", [](const Map& map) {
        return "<interplay.Map " + map.source() + ", " + std::to_string(map.size()) + " lanes>";
      });

  m.def("load_map", [](const std::string& spec, double origin_lat_deg, double origin_lon_deg) {
        MapLoadOptions o;
        o.origin_lat_deg = origin_lat_deg;
        o.origin_lon_deg = origin_lon_deg;
        return std::make_shared<Map>(loadMap(spec, o));
      }, py::arg("spec"), py::arg("origin_lat_deg") = 0.0, py::arg("origin_lon_deg") = 0.0,
      "Loads 'builtin:NAME', a Lanelet2 .osm file (UTM around the origin) or an interplay .json map.");

  py::class_<ScenePrediction>(m, "Prediction", "Rollouts of one predict() call.")
      .def_readonly("t0", &ScenePrediction::t0_s)
      .def_readonly("dt", &ScenePrediction::dt_s)
      .def_readonly("horizon", &ScenePrediction::horizon_s)
      .def_readonly("combinations_total", &ScenePrediction::combinations_total)
      .def_readonly("pruned_probability", &ScenePrediction::pruned_probability)
      .def_property_readonly("agent_ids", [](const ScenePrediction& p) {
        std::vector<AgentId> ids;
        for (const auto& a : p.agents) ids.push_back(a.id);
        return vectorArray(ids);
      })
      .def_property_readonly("fallback_ids", [](const ScenePrediction& p) {
        std::vector<AgentId> ids;
        for (const auto& a : p.agents)
          if (a.fallback) ids.push_back(a.id);
        return vectorArray(ids);
      }, "Ids of the agents predicted by the lane-cv fallback (beyond the joint filter's 64 agents at once).")
      .def("is_fallback", [](const ScenePrediction& p, AgentId id) { return agentOf(p, id).fallback; }, py::arg("agent_id"),
           "True when the agent's modes come from the lane-cv fallback, not the scene model.")
      .def("modes", [](const ScenePrediction& p, AgentId id) { return modeArrays(agentOf(p, id)); }, py::arg("agent_id"),
           "(probabilities (M,), points (M, H, 5) = t, x, y, theta, v, sigmas (M, H)), most probable first.")
      .def("mode_routes", [](const ScenePrediction& p, AgentId id) {
        py::list l;
        for (const auto& mode : agentOf(p, id).modes) l.append(vectorArray(mode.route));
        return l;
      }, py::arg("agent_id"), "Lane ids of every mode's route.")
      .def("explanations", [](const ScenePrediction& p, AgentId id) { return explanationsOf(agentOf(p, id)); },
           py::arg("agent_id"),
           "Per mode (most probable first): {'variant': str, 'steps': [{'influence', 'accel', 'bound', 'other', "
           "'at_route_s'} per point]}: which influence bound the rollout's action at each step.");

  py::class_<Engine>(m, "Engine",
                     "Scene filter and interactive predictor on one map. One Engine per thread; the GIL is "
                     "released during update() and predict().")
      .def(py::init([](const py::object& map, const py::object& config, const std::string& config_file, int threads,
                       double time_budget_ms, std::size_t min_particles, const std::string& model) {
             EngineOptions o = engineOptions(configText(config), config_file, threads, time_budget_ms, min_particles, model);
             if (py::isinstance<py::str>(map)) {
               o.map = map.cast<std::string>();
               return std::make_unique<Engine>(o);
             }
             if (!py::isinstance<Map>(map)) throw py::type_error("map: expected a map spec string or an interplay.Map");
             return std::make_unique<Engine>(map.cast<MapPtr>(), o);
           }),
           py::arg("map") = "builtin:intersection4", py::arg("config") = py::none(), py::arg("config_file") = "",
           py::arg("threads") = -1, py::arg("time_budget_ms") = 0.0, py::arg("min_particles") = 100,
           py::arg("model") = "interactive",
           "map: spec string or Map; config: JSON string or dict (docs/config.md), None = 'paper'; model: "
           "'interactive', 'map-based', 'lane-cv', 'ctrv' or 'cv' (the baselines have no intentions()).")
      .def("update", [](Engine& e, double t, const py::object& ids, const py::object& states, const py::object& sizes) {
             const auto id = idArray(ids);
             const py::ssize_t n = id.shape(0);
             const auto st = realArray(states, "states", n, 4, "(n, 4) = x, y, theta, v");
             std::optional<py::array_t<double, py::array::c_style>> sz;
             if (!sizes.is_none()) sz = realArray(sizes, "sizes", n, 2, "(n, 2) = length, width");
             std::vector<Measurement> z(static_cast<std::size_t>(n));
             const double* s = st.data();
             for (std::size_t i = 0; i < z.size(); ++i) {
               z[i] = {id.at(static_cast<py::ssize_t>(i)), s[4 * i], s[4 * i + 1], s[4 * i + 2], s[4 * i + 3]};
               if (sz) {
                 z[i].length_m = sz->data()[2 * i];
                 z[i].width_m = sz->data()[2 * i + 1];
               }
             }
             py::gil_scoped_release release;
             e.update(t, z);
           },
           py::arg("t"), py::arg("ids"), py::arg("states"), py::arg("sizes") = py::none(),
           "One update at time t (s): ids (n,) integers, states (n, 4) = x, y, theta, v, sizes (n, 2) or None.")
      .def("remove", &Engine::remove, py::arg("agent_id"))
      .def("intentions", [](const Engine& e) {
        py::list l;
        for (const auto& it : e.intentions()) l.append(intentionDict(it));
        return l;
      }, "Per agent: id, on_map, routes (lane id arrays), route_probabilities, maneuvers, mean_state.")
      .def("combinations", [](const Engine& e) {
        py::list l;
        for (const auto& c : e.combinations()) {
          py::list parts;
          for (const auto& part : c.parts) {
            py::dict pd;
            pd["agent"] = part.agent;
            pd["route"] = part.route;
            pd["orders"] = ordersOf(part.orders);
            parts.append(pd);
          }
          py::dict cd;
          cd["parts"] = parts;
          cd["probability"] = c.probability;
          l.append(cd);
        }
        return l;
      }, "The joint (route, passing order) combinations in the particle set with their probabilities: "
         "parts (agent, route index into intentions()' routes or -1 off the map, orders (other, before)).")
      .def("route_probabilities", [](const Engine& e, AgentId id) {
        for (const auto& it : e.intentions())
          if (it.id == id) return intentionDict(it)["route_probabilities"].cast<py::array>();
        throw InputError("route_probabilities: agent " + std::to_string(id) + " is not tracked");
      }, py::arg("agent_id"))
      .def("predict", [](const Engine& e, double horizon_s, double min_probability, std::size_t max_combinations) {
             PredictOptions o;
             o.horizon_s = horizon_s;
             o.min_probability = min_probability;
             o.max_combinations = max_combinations;
             py::gil_scoped_release release;
             return e.predict(o);
           },
           py::arg("horizon_s") = 10.0, py::arg("min_probability") = 0.0, py::arg("max_combinations") = 0)
      .def("diagnostics", [](const Engine& e) { return diagnosticsDict(e.diagnostics()); },
           "What the last update did, with its wall times in ms (ms_total, ms_propagate, ...).")
      .def("set_time_budget", &Engine::setTimeBudget, py::arg("budget_ms"), py::arg("min_particles") = 100)
      .def_property_readonly("time", &Engine::time)
      .def_property_readonly("particles", [](const Engine& e) { return e.info().particles; })
      .def_property_readonly("model", [](const Engine& e) { return e.info().model; })
      .def_property_readonly("config_json", [](const Engine& e) { return e.info().config_json; })
      .def_property_readonly("map", [](const Engine& e) { return std::const_pointer_cast<Map>(e.sharedMap()); });

  m.def("ml_fde", [](const ScenePrediction& p, AgentId id, const py::object& truth, double horizon_s) {
        const auto t = truthOf(truth);
        return optionalFloat(mlFde(agentOf(p, id), t, p.t0_s, horizon_s));
      }, py::arg("prediction"), py::arg("agent_id"), py::arg("truth"), py::arg("horizon_s"),
      "Final displacement error of the most probable mode (m), None when the truth is too short. "
      "truth: (T, 5) = t, x, y, theta, v.");
  m.def("min_ade", [](const ScenePrediction& p, AgentId id, const py::object& truth, double horizon_s, std::size_t k) {
        const auto t = truthOf(truth);
        return optionalFloat(minAde(agentOf(p, id), t, p.t0_s, horizon_s, k));
      }, py::arg("prediction"), py::arg("agent_id"), py::arg("truth"), py::arg("horizon_s"), py::arg("k") = 6);
  m.def("min_fde", [](const ScenePrediction& p, AgentId id, const py::object& truth, double horizon_s, std::size_t k) {
        const auto t = truthOf(truth);
        return optionalFloat(minFde(agentOf(p, id), t, p.t0_s, horizon_s, k));
      }, py::arg("prediction"), py::arg("agent_id"), py::arg("truth"), py::arg("horizon_s"), py::arg("k") = 6);
  m.def("is_miss", [](const ScenePrediction& p, AgentId id, const py::object& truth, double horizon_s, std::size_t k) {
        const auto t = truthOf(truth);
        const auto r = isMiss(agentOf(p, id), t, p.t0_s, horizon_s, k);
        return r ? py::object(py::bool_(*r)) : py::object(py::none());
      }, py::arg("prediction"), py::arg("agent_id"), py::arg("truth"), py::arg("horizon_s"), py::arg("k") = 6,
      "INTERPRET miss (True when all of the K most probable modes miss).");
  m.def("weighted_rmse", [](const ScenePrediction& p, AgentId id, const py::object& truth, double horizon_s) {
        const auto t = truthOf(truth);
        return optionalFloat(weightedRmse(agentOf(p, id), t, p.t0_s, horizon_s));
      }, py::arg("prediction"), py::arg("agent_id"), py::arg("truth"), py::arg("horizon_s"), "Paper eq. 8 (m).");
  m.def("mixture_nll", [](const ScenePrediction& p, AgentId id, const py::object& truth, double horizon_s,
                          double sigma_floor_m) {
        const auto t = truthOf(truth);
        return optionalFloat(mixtureNll(agentOf(p, id), t, p.t0_s, horizon_s, sigma_floor_m));
      }, py::arg("prediction"), py::arg("agent_id"), py::arg("truth"), py::arg("horizon_s"),
      py::arg("sigma_floor_m") = 0.1, "Mixture negative log-likelihood (nats).");
  m.def("route_kl", [](const py::object& probabilities, std::size_t true_route, double floor) {
        const auto p = realArray(probabilities, "route_probabilities", -1, 0, "(R,)");
        if (true_route >= static_cast<std::size_t>(p.shape(0)))
          throw InputError("route_kl: true_route " + std::to_string(true_route) + " is out of range");
        return routeKl(std::span<const double>(p.data(), static_cast<std::size_t>(p.shape(0))), true_route, floor);
      }, py::arg("route_probabilities"), py::arg("true_route"), py::arg("floor") = 1e-3, "Paper eq. 6 (nats).");
}
