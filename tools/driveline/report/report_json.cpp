#include "report_json.hpp"

#include <cmath>

namespace dl::report {

using nlohmann::ordered_json;

double rounded(double v, int digits) {
  if (v == 0.0 || !std::isfinite(v)) return v;
  const double scale = std::pow(10.0, digits - 1 - static_cast<int>(std::floor(std::log10(std::fabs(v)))));
  return std::round(v * scale) / scale;
}

ordered_json numbers(const std::vector<double>& v) {
  ordered_json a = ordered_json::array();
  for (double x : v) a.push_back(std::isfinite(x) ? ordered_json(rounded(x)) : ordered_json(nullptr));
  return a;
}

ordered_json decimated_json(const MinMaxDecimator& d, const std::vector<std::string>& names) {
  ordered_json j;
  j["width_s"] = d.width_s();
  j["names"] = ordered_json::array();
  j["min"] = ordered_json::array();
  j["max"] = ordered_json::array();
  for (std::size_t c = 0; c < d.channels(); ++c) {
    j["names"].push_back(names.at(c));
    ordered_json lo = ordered_json::array();
    ordered_json hi = ordered_json::array();
    for (std::size_t b = 0; b < d.buckets(); ++b) {
      const MinMax& m = d.at(b, c);
      lo.push_back(m.any ? ordered_json(rounded(m.min)) : ordered_json(nullptr));
      hi.push_back(m.any ? ordered_json(rounded(m.max)) : ordered_json(nullptr));
    }
    j["min"].push_back(std::move(lo));
    j["max"].push_back(std::move(hi));
  }
  return j;
}

}  // namespace dl::report
