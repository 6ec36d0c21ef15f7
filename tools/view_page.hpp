#pragma once
// The HTML page of `interplay view`: tools/view/view.html with its style (view.css), its script
// (view.js) and the page data put in, compiled into the program (view_assets.cpp, generated).

#include <string>

namespace interplay::cli {

/// The whole page: no external file, no network; it works from file:// offline. `page_json` is
/// the page data (ViewRecorder), `title` the document title.
std::string viewPageHtml(const std::string& page_json, const std::string& title);

}  // namespace interplay::cli
