# Lane matching, route search, route relations and conflict areas with their priorities, and the
# map summary (it counts the routes from every entry lane, so it sits above the route search).
interplay_module(routing
  SOURCES
    src/lane_matching.cpp
    src/route.cpp
    src/route_search.cpp
    src/conflict_area.cpp
    src/route_relations.cpp
    src/map_report.cpp
  USES map
  PRIVATE nlohmann_json::nlohmann_json)
