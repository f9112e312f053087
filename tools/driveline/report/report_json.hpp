// report_json.hpp — the reports' number formatting: plots need 4-5 significant digits (the full
// 17 would triple an hour's report), a non-finite value is a JSON null, and a decimated trace is
// {"width_s", "names", "min": [[...] per name], "max": [...]}.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "decimator.hpp"

namespace dl::report {

[[nodiscard]] double rounded(double v, int digits = 5);
[[nodiscard]] nlohmann::ordered_json numbers(const std::vector<double>& v);  // rounded, NaN as null
// `names` has one entry per decimator channel.
[[nodiscard]] nlohmann::ordered_json decimated_json(const MinMaxDecimator& d, const std::vector<std::string>& names);

}  // namespace dl::report
