#pragma once
// The Lanelet2 OSM parser behind loadOsmMap (internal to the map module). One parse reads the XML
// (osm_xml.cpp), assembles the lanelets from their bound ways (osm_lanelets.cpp), applies the
// regulatory elements (osm_regulatory.cpp) and hands the lanes to the MapBuilder (osm_loader.cpp).

#include "interplay/map/map_builder.hpp"
#include "interplay/map/osm_loader.hpp"

#include <pugixml.hpp>

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <variant>
#include <vector>

namespace interplay::osm {

using Tags = std::vector<std::pair<std::string_view, std::string_view>>;

struct Way {
  std::vector<Vec2> points;
  std::vector<std::int64_t> node_ids;  // of the points, for joining ways at shared nodes
  std::string_view type;
  std::string_view subtype;
};

struct Member {
  std::string_view type;  // "node", "way" or "relation"
  std::int64_t ref = 0;
  std::string_view role;
};

struct Relation {
  std::int64_t id = 0;
  Tags tags;
  std::vector<Member> members;
};

/// One direction of travel over a lanelet: the lanelet itself or, for one_way=no, its reverse.
struct Direction {
  LaneSpec spec;
  Vec2 end{0.0, 0.0};  // where its stop line would be: the end of its right bound
};

struct Lanelet {
  std::int64_t id = 0;
  std::vector<Direction> directions;  // [0] forward, [1] reverse when two-way
  std::vector<Vec2> left;             // raw, as in the file
  std::vector<Vec2> right;
  std::optional<double> tagged_speed_mps;
  std::vector<std::int64_t> element_refs;  // regulatory_element members, deduplicated
};

/// Whether a rule's line means a full stop: the builder's default for the rule kind, (for
/// right_of_way) whether the line is drawn as a stop line, or never (a `fallback=yes` element).
enum class StopKind { KindDefault, IfDrawnAsStopLine, Never };

/// A candidate ref line of a rule, by way id.
struct RefLine {
  std::int64_t way_id = 0;
  const Way* way = nullptr;
};

// Readers of ids, numbers, speeds and tags shared by the parts (osm_loader.cpp).
std::optional<std::int64_t> parseId(std::string_view text);
std::optional<double> parseNumber(std::string_view text);
/// "50", "50 km/h", "50kmh", "30mph", "15 mph", "10 m/s" in m/s; a bare number is km/h, the OSM
/// convention for speeds.
std::optional<double> parseSpeedMps(std::string_view text);
std::optional<std::string_view> findTag(const Tags& tags, std::string_view key);
std::string countsText(const std::map<std::string, int>& counts);
/// Whether a traffic sign type names a stop sign (osm_regulatory.cpp).
bool isStopSign(std::string_view sign_type);

class OsmParser {
 public:
  OsmParser(std::string source, const OsmLoadOptions& options)
      : source_(std::move(source)), options_(options), builder_(source_, options.build) {}

  Map parse(const std::string& text);

 private:
  std::string at(std::string_view kind, std::int64_t id) const;

  // osm_xml.cpp: the nodes (projected), ways and relations of the XML document.
  void readNodes(const std::vector<pugi::xml_node>& elements);
  void readWays(const std::vector<pugi::xml_node>& elements);
  void readRelations(const std::vector<pugi::xml_node>& elements);

  // osm_lanelets.cpp: lanelets from their bound ways, one LaneSpec per direction of travel.
  struct Bound {
    std::vector<Vec2> points;
    std::int64_t way_id = 0;
  };
  std::variant<Bound, std::string> bound(const Relation& relation, std::string_view role);
  void readLanelets();
  Lanelet* findLanelet(std::int64_t id);

  // osm_regulatory.cpp: the regulatory elements (rules, stop and yield lines, speed limits).
  std::vector<RefLine> refLines(const Relation& element);
  std::pair<double, double> fit(const RefLine& line, const Lanelet& lanelet,
                                const Direction& direction) const;
  static bool usableFit(const std::pair<double, double>& score);
  static bool betterFit(const std::pair<double, double>& a, const std::pair<double, double>& b);
  void addRule(Lanelet& lanelet, std::int64_t element_id, RuleKind kind, RuleRole role,
               const std::vector<RefLine>& candidates, StopKind stop_kind);
  void warnMissingLanelet(const Relation& element, std::int64_t lanelet_id, std::string_view role);
  void applyRightOfWay(const Relation& element, bool all_way_stop,
                       const std::vector<std::int64_t>& referencing);
  void applyTrafficLight(const Relation& element, const std::vector<std::int64_t>& referencing);
  std::string signType(const Relation& element) const;
  /// Applies a stop sign; false when the element's sign is not a stop sign (left to the caller).
  bool applyTrafficSign(const Relation& element, const std::vector<std::int64_t>& referencing);
  void applySpeedLimit(const Relation& element, const std::vector<std::int64_t>& referencing);
  void applyRegulatoryElements();
  void addPlainStopLines();

  // osm_loader.cpp: hands the lanes to the builder.
  Map finish();

  std::string source_;
  OsmLoadOptions options_;
  MapBuilder builder_;
  std::unordered_map<std::int64_t, Vec2> nodes_;
  std::unordered_map<std::int64_t, Way> ways_;
  std::vector<Relation> relations_;
  std::unordered_map<std::int64_t, std::size_t> relation_index_;
  std::vector<Lanelet> lanelets_;
  std::unordered_map<std::int64_t, std::size_t> lanelet_index_;
  std::unordered_set<std::int64_t> ignored_lanelets_;  // non-drivable or skipped with an error
  std::unordered_set<std::int64_t> used_lines_;        // ways that are some rule's ref_line
  std::size_t drivable_lanelets_ = 0;
};

}  // namespace interplay::osm
