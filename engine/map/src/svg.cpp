#include "interplay/map/svg.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace interplay {

namespace {

class SvgWriter {
 public:
  SvgWriter(const Box2& box, double ppm) : box_(box), ppm_(ppm) {}

  double x(const Vec2& p) const { return (p.x() - box_.min.x()) * ppm_; }
  double y(const Vec2& p) const { return (box_.max.y() - p.y()) * ppm_; }
  std::string point(const Vec2& p) const {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f,%.2f", x(p), y(p));
    return buf;
  }
  /// x="..." y="..." attributes (with the given prefix, e.g. "x1"/"y1" as "1").
  std::string xy(const Vec2& p, const char* suffix = "") const {
    char buf[96];
    std::snprintf(buf, sizeof buf, "x%s=\"%.2f\" y%s=\"%.2f\"", suffix, x(p), suffix, y(p));
    return buf;
  }
  std::string points(const std::vector<Vec2>& pts) const {
    std::string s;
    for (const Vec2& p : pts) s += point(p) + " ";
    return s;
  }
  double px(double metres) const { return metres * ppm_; }

 private:
  Box2 box_;
  double ppm_;
};

}  // namespace

std::string mapToSvg(const Map& map, const SvgOptions& options) {
  Box2 box = map.bounds();
  box.min -= Vec2(10.0, 10.0);
  box.max += Vec2(10.0, 10.0);
  const SvgWriter w(box, options.pixels_per_m);
  const double width = (box.max.x() - box.min.x()) * options.pixels_per_m;
  const double height = (box.max.y() - box.min.y()) * options.pixels_per_m;
  std::ostringstream os;
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
     << "\" viewBox=\"0 0 " << width << " " << height << "\">\n"
     << "<title>" << map.source() << "</title>\n"
     << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<g id=\"lanes\">\n";
  for (const Lane& lane : map.lanes()) {
    os << "<polygon points=\"" << w.points(lane.polygon) << "\" fill=\"#dddddd\" fill-opacity=\"0.6\" stroke=\"#555555\" stroke-width=\""
       << w.px(0.08) << "\"><title>lane " << lane.id << "</title></polygon>\n";
  }
  os << "</g>\n<g id=\"centerlines\">\n";
  for (const Lane& lane : map.lanes()) {
    os << "<polyline points=\"" << w.points(lane.centerline.points()) << "\" fill=\"none\" stroke=\"#3366cc\" stroke-width=\""
       << w.px(0.12) << "\"/>\n";
    // An arrow head at the end shows the direction of travel.
    const double L = lane.length();
    const double h = lane.centerline.headingAt(L);
    const Vec2 tip = lane.centerline.back();
    const Vec2 d(std::cos(h), std::sin(h)), n(-d.y(), d.x());
    const double a = std::min(1.5, 0.4 * L);
    os << "<polygon points=\"" << w.points({tip, tip - a * d + 0.5 * a * n, tip - a * d - 0.5 * a * n})
       << "\" fill=\"#3366cc\"/>\n";
  }
  os << "</g>\n";
  if (options.conflicts) {
    os << "<g id=\"conflicts\">\n";
    for (const LaneOverlap& ov : map.overlaps()) {
      if (ov.kind == OverlapKind::Diverging) continue;
      const char* colour = ov.kind == OverlapKind::Crossing ? "#dd2222" : "#2255dd";
      const Lane& la = map.lanes()[ov.a];
      const Lane& lb = map.lanes()[ov.b];
      for (const auto& pts : {la.outline(ov.a_entry_s_m, ov.a_exit_s_m), lb.outline(ov.b_entry_s_m, ov.b_exit_s_m)})
        os << "<polygon points=\"" << w.points(pts) << "\" fill=\"" << colour << "\" fill-opacity=\"0.18\" stroke=\"none\"><title>"
           << (ov.kind == OverlapKind::Crossing ? "crossing " : "merging ") << la.id << " / " << lb.id << "</title></polygon>\n";
    }
    os << "</g>\n";
  }
  if (options.stop_lines) {
    os << "<g id=\"stop_lines\">\n";
    for (const Lane& lane : map.lanes())
      for (const StopLine& sl : lane.stop_lines) {
        const auto [l, r] = lane.crossSectionAt(sl.s_m);
        os << "<line " << w.xy(l, "1") << " " << w.xy(r, "2") << " stroke=\""
           << (sl.must_stop ? "#cc0000" : "#ee8800") << "\" stroke-width=\"" << w.px(0.4) << "\"";
        if (!sl.must_stop) os << " stroke-dasharray=\"" << w.px(0.6) << "\"";
        os << "><title>" << (sl.must_stop ? "stop line " : "yield line ") << sl.source_id << " on lane " << lane.id
           << "</title></line>\n";
      }
    os << "</g>\n";
  }
  if (options.lane_ids) {
    os << "<g id=\"lane_ids\" font-family=\"sans-serif\" font-size=\"" << w.px(1.2) << "\" fill=\"#222222\" text-anchor=\"middle\">\n";
    for (const Lane& lane : map.lanes()) {
      os << "<text " << w.xy(lane.centerline.pointAt(0.5 * lane.length())) << ">" << lane.id << "</text>\n";
    }
    os << "</g>\n";
  }
  os << "</svg>\n";
  return os.str();
}

}  // namespace interplay
