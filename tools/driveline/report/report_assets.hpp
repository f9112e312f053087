// report_assets.hpp — the page's files, embedded at build time (tools/report/embed.cmake writes
// report_assets.cpp from tools/report/template.html, report.js, explain.html, explain.js and the pinned uPlot of
// tools/report/node_modules): the generated report needs no network and no file beside it.
#pragma once

#include <string>

namespace dl::report::assets {

[[nodiscard]] std::string page_template();  // template.html, with @@UPLOT_CSS@@ ... @@DATA@@ markers
[[nodiscard]] std::string report_js();
[[nodiscard]] std::string uplot_js();          // uPlot.iife.min.js
[[nodiscard]] std::string uplot_css();         // uPlot.min.css
[[nodiscard]] std::string report_css();        // report.css: the two pages' shared styles
[[nodiscard]] std::string explain_template();  // explain.html: the explain report's page
[[nodiscard]] std::string explain_js();

}  // namespace dl::report::assets
