#include "explain_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "decimator.hpp"
#include "page.hpp"
#include "report_assets.hpp"
#include "report_json.hpp"

namespace dl::report {
namespace {

using nlohmann::ordered_json;

// As the run report's timeline: a chart is at most a few thousand pixels wide.
constexpr std::size_t overview_buckets = 4096;

bool has_sample(std::span<const double> s) {
  return std::any_of(s.begin(), s.end(), [](double v) { return std::isfinite(v); });
}

double at(std::span<const double> s, std::size_t i) { return i < s.size() ? s[i] : std::nan(""); }

}  // namespace

ordered_json explain_overview_json(double rate_hz, std::span<const OverviewChannel> channels) {
  std::vector<const OverviewChannel*> kept;
  std::size_t rows = 0;
  for (const OverviewChannel& c : channels) {
    if (!has_sample(c.recorded)) continue;
    kept.push_back(&c);
    rows = std::max(rows, c.recorded.size());
  }
  const std::size_t n = 3 * kept.size();
  std::vector<std::string> names;
  for (const OverviewChannel* c : kept) {
    for (const char* part : {"/recorded", "/before", "/after"}) names.push_back(c->name + part);
  }
  if (n == 0 || !(rate_hz > 0.0)) return {{"width_s", 0.0}, {"names", names}, {"min", {}}, {"max", {}}};
  MinMaxDecimator d(n, overview_buckets, 1.0 / rate_hz);
  std::vector<double> values(n);
  const auto valid = std::make_unique<bool[]>(n);  // span<const bool> needs contiguous bools
  for (std::size_t i = 0; i < rows; ++i) {
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const double rec = at(kept[k]->recorded, i);
      values[3 * k] = rec;
      values[3 * k + 1] = rec - at(kept[k]->before, i);
      values[3 * k + 2] = rec - at(kept[k]->after, i);
    }
    for (std::size_t k = 0; k < n; ++k) valid[k] = std::isfinite(values[k]);
    d.add(static_cast<double>(i) / rate_hz, values, std::span<const bool>(valid.get(), n));
  }
  return decimated_json(d, names);
}

ordered_json explain_report_data(const ordered_json& explain, const ExplainSource& source, const ordered_json& overview,
                                 std::span<const OverviewEvent> events) {
  ordered_json ev = ordered_json::array();
  for (const OverviewEvent& e : events)
    ev.push_back({{"t_s", rounded(e.t_s, 7)}, {"type", e.type}, {"gear", e.gear}, {"heldout", e.heldout}});
  return {{"format", "driveline-explain-report"},
          {"version", 1},
          {"source",
           {{"vehicle", source.vehicle_path},
            {"analyzer", source.analyzer_path},
            {"dbc", source.dbc_path},
            {"log", source.log_path},
            {"wall_s", source.wall_s}}},
          {"explain", explain},
          {"overview", overview},
          {"events", ev}};
}

std::string render_explain_report(const ordered_json& data) {
  const std::array<PagePart, 5> parts = {
      PagePart{"@@UPLOT_CSS@@", assets::uplot_css(), false}, PagePart{"@@REPORT_CSS@@", assets::report_css(), false},
      PagePart{"@@UPLOT_JS@@", assets::uplot_js()}, PagePart{"@@EXPLAIN_JS@@", assets::explain_js()},
      PagePart{"@@DATA@@", script_safe_json(data)}};
  return fill_page(assets::explain_template(), parts);
}

}  // namespace dl::report
