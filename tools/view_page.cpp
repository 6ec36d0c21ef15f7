#include "view_page.hpp"

#include "interplay/error.hpp"

#include <algorithm>
#include <string_view>
#include <vector>

namespace interplay::cli {

namespace view_assets {
extern const std::string_view kHtml, kScript, kStyle;  // view_assets.cpp, generated from tools/view/
}

namespace {

std::string escapeHtml(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// JSON inside <script>: "</" and "<!--" may only occur in strings, where "<\/" and "<\u0021--"
// mean the same.
std::string scriptSafe(const std::string& json) {
  std::string out;
  out.reserve(json.size() + 16);
  for (std::size_t i = 0; i < json.size(); ++i) {
    if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') {
      out += "<\\/";
      ++i;
    } else if (json.compare(i, 4, "<!--") == 0) {
      out += "<\\u0021--";
      i += 3;
    } else {
      out += json[i];
    }
  }
  return out;
}

}  // namespace

std::string viewPageHtml(const std::string& page_json, const std::string& title) {
  // The markers are found in the template itself, so that nothing put in can be taken for one.
  const std::string_view html = view_assets::kHtml;
  struct Part {
    std::string_view marker;
    std::string content;
    std::size_t at = std::string_view::npos;
  };
  std::vector<Part> parts{{"@TITLE@", escapeHtml(title)},
                          {"/*@STYLE@*/", std::string(view_assets::kStyle)},
                          {"/*@SCRIPT@*/", std::string(view_assets::kScript)},
                          {"@DATA@", scriptSafe(page_json)}};
  for (Part& p : parts) {
    p.at = html.find(p.marker);
    if (p.at == std::string_view::npos || html.find(p.marker, p.at + 1) != std::string_view::npos)
      throw Error("view: the page template must hold " + std::string(p.marker) + " once (internal error)");
  }
  std::sort(parts.begin(), parts.end(), [](const Part& a, const Part& b) { return a.at < b.at; });
  std::string page;
  std::size_t size = html.size();
  for (const Part& p : parts) size += p.content.size();
  page.reserve(size);
  std::size_t from = 0;
  for (const Part& p : parts) {
    page.append(html.substr(from, p.at - from));
    page.append(p.content);
    from = p.at + p.marker.size();
  }
  page.append(html.substr(from));
  return page;
}

}  // namespace interplay::cli
