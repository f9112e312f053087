// page.hpp — one self-contained HTML page from a template with @@NAME@@ markers: the embedded
// assets and the data blob put in, in one pass. Shared by the run report and the explain report.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace dl::report {

struct PagePart {
  std::string_view marker;  // e.g. "@@REPORT_JS@@"
  std::string text;
  bool script = true;  // inside a <script>: must not contain "</script"
};

// The data blob for a <script type="application/json"> block: '<' written as \u003c (it only
// occurs inside JSON strings, where that escape means the same), so no "</script>" in a file name
// can end the block early.
[[nodiscard]] std::string script_safe_json(const nlohmann::ordered_json& data);

// `page` with every marker of `parts` replaced by its text; inserted text is never searched for
// markers. Throws std::runtime_error when a script part contains "</script" (the build's assets
// never should; tests/report checks them).
[[nodiscard]] std::string fill_page(std::string_view page, std::span<const PagePart> parts);

}  // namespace dl::report
