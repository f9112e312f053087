#include "page.hpp"

#include <stdexcept>

namespace dl::report {

std::string script_safe_json(const nlohmann::ordered_json& data) {
  std::string blob;
  for (char c : data.dump()) {
    if (c == '<') {
      blob += "\\u003c";
    } else {
      blob += c;
    }
  }
  return blob;
}

std::string fill_page(std::string_view page, std::span<const PagePart> parts) {
  std::size_t inserted = 0;
  for (const PagePart& p : parts) {
    if (p.script && p.text.find("</script") != std::string::npos)
      throw std::runtime_error("report: an embedded script contains </script");
    inserted += p.text.size();
  }
  std::string out;
  out.reserve(page.size() + inserted);
  std::size_t at = 0;
  while (true) {
    std::size_t best = std::string_view::npos;
    const PagePart* which = nullptr;
    for (const PagePart& p : parts) {
      const std::size_t k = page.find(p.marker, at);
      if (k < best) {
        best = k;
        which = &p;
      }
    }
    if (which == nullptr) break;
    out.append(page.substr(at, best - at));
    out += which->text;
    at = best + which->marker.size();
  }
  out.append(page.substr(at));
  return out;
}

}  // namespace dl::report
