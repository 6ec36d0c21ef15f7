// Reading the OSM XML: nodes (projected to the map frame, or local_x/local_y), ways and relations.

#include "osm_parser.hpp"

#include "interplay/error.hpp"

namespace interplay::osm {

namespace {

Tags readTags(const pugi::xml_node& element) {
  Tags tags;
  for (const pugi::xml_node tag : element.children("tag"))
    tags.emplace_back(tag.attribute("k").value(), tag.attribute("v").value());
  return tags;
}

}  // namespace

void OsmParser::readNodes(const std::vector<pugi::xml_node>& elements) {
  struct RawNode {
    std::int64_t id = 0;
    std::optional<double> lat, lon, x, y;
    bool has_latlon_attributes = false;
  };
  std::vector<RawNode> raw;
  raw.reserve(elements.size());
  bool all_local = true;
  std::size_t without_local = 0;
  for (const pugi::xml_node& element : elements) {
    const pugi::xml_attribute id_attribute = element.attribute("id");
    const std::optional<std::int64_t> id = parseId(id_attribute.value());
    if (!id) {
      builder_.error(source_ + ": node with id '" + std::string(id_attribute.value()) +
                     "' is not an integer id; node skipped");
      continue;
    }
    RawNode node;
    node.id = *id;
    const pugi::xml_attribute lat = element.attribute("lat"), lon = element.attribute("lon");
    node.has_latlon_attributes = lat && lon;
    node.lat = parseNumber(lat.value());
    node.lon = parseNumber(lon.value());
    for (const pugi::xml_node tag : element.children("tag")) {
      const std::string_view key = tag.attribute("k").value();
      if (key == "local_x")
        node.x = parseNumber(tag.attribute("v").value());
      else if (key == "local_y")
        node.y = parseNumber(tag.attribute("v").value());
    }
    if (!node.x || !node.y) {
      all_local = false;
      ++without_local;
    }
    raw.push_back(node);
  }
  const bool use_local = options_.prefer_local_xy && all_local && !raw.empty();
  if (options_.prefer_local_xy && without_local > 0 && without_local < raw.size())
    builder_.warn(source_ + ": " + std::to_string(without_local) + " of " +
                  std::to_string(raw.size()) +
                  " nodes have no numeric local_x/local_y; using lat/lon for all nodes");

  std::optional<UtmProjector> projector;
  if (!use_local) projector.emplace(options_.origin_lat_deg, options_.origin_lon_deg);
  nodes_.reserve(raw.size());
  for (const RawNode& node : raw) {
    Vec2 p;
    if (use_local) {
      p = Vec2(*node.x, *node.y);
    } else {
      if (!node.lat || !node.lon) {
        builder_.error(at("node", node.id) +
                       (node.has_latlon_attributes
                            ? "lat/lon is not numeric; node skipped"
                            : "no lat/lon attributes (and no local_x/local_y on every node); "
                              "node skipped"));
        continue;
      }
      try {
        p = projector->forward(*node.lat, *node.lon);
      } catch (const InputError& e) {
        // Every further node would fail the same way: the origin does not suit the map.
        throw InputError(at("node", node.id) + e.what());
      }
    }
    if (!nodes_.emplace(node.id, p).second)
      builder_.warn(at("node", node.id) + "duplicate node id; the first one is kept");
  }
}

void OsmParser::readWays(const std::vector<pugi::xml_node>& elements) {
  ways_.reserve(elements.size());
  for (const pugi::xml_node& element : elements) {
    const std::optional<std::int64_t> id = parseId(element.attribute("id").value());
    if (!id) {
      builder_.error(source_ + ": way with id '" + std::string(element.attribute("id").value()) +
                     "' is not an integer id; way skipped");
      continue;
    }
    Way way;
    std::vector<std::string> missing;
    for (const pugi::xml_node nd : element.children("nd")) {
      const std::optional<std::int64_t> ref = parseId(nd.attribute("ref").value());
      const auto found = ref ? nodes_.find(*ref) : nodes_.end();
      if (found == nodes_.end()) {
        std::string name = ref ? std::to_string(*ref) : std::string(nd.attribute("ref").value());
        missing.push_back(std::move(name));
      } else {
        way.points.push_back(found->second);
        way.node_ids.push_back(*ref);
      }
    }
    for (const pugi::xml_node tag : element.children("tag")) {
      const std::string_view key = tag.attribute("k").value();
      if (key == "type")
        way.type = tag.attribute("v").value();
      else if (key == "subtype")
        way.subtype = tag.attribute("v").value();
    }
    if (!missing.empty()) {
      std::string list;
      for (std::size_t i = 0; i < missing.size() && i < 5; ++i)
        list += (i ? ", " : "") + missing[i];
      if (missing.size() > 5) list += ", ...";
      builder_.warn(at("way", *id) + std::to_string(missing.size()) +
                    (missing.size() == 1 ? " node is" : " nodes are") + " missing (" + list +
                    "); dropped from the way" +
                    (way.points.size() < 2 ? "; fewer than two points remain, way skipped" : ""));
    }
    if (!ways_.emplace(*id, std::move(way)).second)
      builder_.warn(at("way", *id) + "duplicate way id; the first one is kept");
  }
}

void OsmParser::readRelations(const std::vector<pugi::xml_node>& elements) {
  relations_.reserve(elements.size());
  for (const pugi::xml_node& element : elements) {
    const std::optional<std::int64_t> id = parseId(element.attribute("id").value());
    if (!id) {
      builder_.error(source_ + ": relation with id '" +
                     std::string(element.attribute("id").value()) +
                     "' is not an integer id; relation skipped");
      continue;
    }
    Relation relation;
    relation.id = *id;
    relation.tags = readTags(element);
    for (const pugi::xml_node member : element.children("member")) {
      const std::optional<std::int64_t> ref = parseId(member.attribute("ref").value());
      if (!ref) {
        builder_.warn(at("relation", *id) + "member ref '" +
                      std::string(member.attribute("ref").value()) +
                      "' is not an integer id; member ignored");
        continue;
      }
      relation.members.push_back(
          {member.attribute("type").value(), *ref, member.attribute("role").value()});
    }
    if (relation_index_.count(*id) != 0) {
      builder_.warn(at("relation", *id) + "duplicate relation id; the first one is kept");
      continue;
    }
    relation_index_.emplace(*id, relations_.size());
    relations_.push_back(std::move(relation));
  }
}

}  // namespace interplay::osm
