// report_page.hpp — the data block of a report page (run_report.hpp, explain_report.hpp): the JSON
// between <script type="application/json" id="report-data"> and its </script>, which the page
// writer keeps free of '<' (so the first </script> after the tag is the block's own).
#pragma once

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace report_page {

inline std::string data_block(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"report-data\">";
  const std::size_t a = page.find(open);
  if (a == std::string::npos) throw std::runtime_error("report page: no report-data block");
  const std::size_t b = page.find("</script>", a);
  if (b == std::string::npos) throw std::runtime_error("report page: the report-data block does not end");
  return page.substr(a + open.size(), b - a - open.size());
}

// Parsed as `Json` (ordered by default: the page keeps the writer's key order).
template <class Json = nlohmann::ordered_json>
Json data(const std::string& page) {
  return Json::parse(data_block(page));
}

}  // namespace report_page
