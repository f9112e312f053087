#include "config/text.hpp"

#include <array>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <memory>

namespace dl::config {

FileText read_file(const std::string& path) {
  FileText out;
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), std::fclose);
  if (!f) {
    out.error = std::string("cannot open: ") + std::strerror(errno);
    return out;
  }
  std::array<char, 65536> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0) out.text.append(buf.data(), n);
  if (std::ferror(f.get()) != 0) out.error = std::string("read error: ") + std::strerror(errno);
  return out;
}

std::string format_number(double v) {
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return {buf.data(), r.ptr};
}

}  // namespace dl::config
