// decompress.cpp — the xz (liblzma) and gzip (zlib) stream decoders behind the candump reader.
#include "can/decompress.hpp"

#include <lzma.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstring>

namespace dl::can {
namespace {

bool starts_with(std::string_view head, std::initializer_list<unsigned char> magic) noexcept {
  if (head.size() < magic.size()) return false;
  return std::equal(magic.begin(), magic.end(), head.begin(),
                    [](unsigned char m, char c) { return m == static_cast<unsigned char>(c); });
}

const char* xz_error_text(lzma_ret r) noexcept {
  switch (r) {
    case LZMA_BUF_ERROR:
      return "the file ends inside the compressed stream (truncated)";
    case LZMA_DATA_ERROR:
      return "compressed data is corrupt";
    case LZMA_FORMAT_ERROR:
      return "not an xz stream (corrupt header)";
    case LZMA_OPTIONS_ERROR:
      return "unsupported xz options";
    case LZMA_MEMLIMIT_ERROR:
      return "needs more than 256 MiB to decompress";
    case LZMA_MEM_ERROR:
      return "out of memory";
    default:
      return "decoder error";
  }
}

}  // namespace

Compression sniff_compression(std::string_view head) noexcept {
  if (starts_with(head, {0xFD, 0x37, 0x7A, 0x58, 0x5A, 0x00})) return Compression::xz;
  if (starts_with(head, {0x1F, 0x8B})) return Compression::gzip;
  if (starts_with(head, {0x28, 0xB5, 0x2F, 0xFD})) return Compression::zstd;
  if (starts_with(head, {0x04, 0x22, 0x4D, 0x18})) return Compression::lz4;
  if (head.size() >= 4 && head.substr(0, 3) == "BZh" && head[3] >= '1' && head[3] <= '9') return Compression::bzip2;
  return Compression::none;
}

const char* compression_name(Compression kind) noexcept {
  switch (kind) {
    case Compression::xz:
      return "xz";
    case Compression::gzip:
      return "gzip";
    case Compression::zstd:
      return "zstd";
    case Compression::bzip2:
      return "bzip2";
    case Compression::lz4:
      return "lz4";
    case Compression::none:
      break;
  }
  return "uncompressed";
}

struct Decompressor::Streams {
  lzma_stream xz{};  // zeroed is LZMA_STREAM_INIT
  z_stream gz{};
  bool gz_member_open = false;  // inside a gzip member: an end of file here is a truncation
};

Decompressor::Decompressor(Compression kind, std::FILE* file, std::string_view head, std::size_t input_bytes)
    : kind_(kind), file_(file), input_(std::max(input_bytes, head.size())), streams_(std::make_unique<Streams>()) {
  std::memcpy(input_.data(), head.data(), head.size());
  input_read_ = head.size();
  if (kind_ == Compression::xz) {
    lzma_stream& s = streams_->xz;
    const lzma_ret r = lzma_stream_decoder(&s, max_xz_memory_bytes, LZMA_CONCATENATED);
    if (r != LZMA_OK) fail(std::string("cannot start the decoder: ") + xz_error_text(r), head.size());
    s.next_in = input_.data();
    s.avail_in = head.size();
  } else if (kind_ == Compression::gzip) {
    z_stream& z = streams_->gz;
    if (inflateInit2(&z, 15 + 16) != Z_OK)
      fail("cannot start the decoder: out of memory", head.size());  // 16: gzip only
    z.next_in = input_.data();
    z.avail_in = static_cast<uInt>(head.size());
  } else {
    fail("not a format this reader decompresses", head.size());
  }
}

Decompressor::~Decompressor() {
  if (kind_ == Compression::xz) lzma_end(&streams_->xz);
  if (kind_ == Compression::gzip) inflateEnd(&streams_->gz);
}

std::size_t Decompressor::read(char* dst, std::size_t capacity) {
  if (finished_) return 0;
  return kind_ == Compression::xz ? read_xz(dst, capacity) : read_gzip(dst, capacity);
}

// Refills the compressed-input buffer; 0 at the end of the file (a read error is kept).
std::size_t Decompressor::fill_input() {
  if (input_eof_) return 0;
  const std::size_t n = std::fread(input_.data(), 1, input_.size(), file_);
  input_read_ += n;
  if (n == 0) {
    input_eof_ = true;
    if (std::ferror(file_) != 0) fail(std::string("read error: ") + std::strerror(errno), 0);
  }
  return n;
}

void Decompressor::fail(const std::string& what, std::size_t unread_input) {
  finished_ = true;
  if (!error_.empty()) return;  // the first problem is the one to name
  error_ = std::string(compression_name(kind_)) + ": " + what + " at compressed byte " +
           std::to_string(input_read_ - unread_input);
}

std::size_t Decompressor::read_xz(char* dst, std::size_t capacity) {
  lzma_stream& s = streams_->xz;
  s.next_out = reinterpret_cast<std::uint8_t*>(dst);
  s.avail_out = capacity;
  while (s.avail_out > 0 && !finished_) {
    if (s.avail_in == 0 && !input_eof_) {
      s.avail_in = fill_input();
      s.next_in = input_.data();
    }
    // LZMA_FINISH once the file is read: a stream cut short then says so (LZMA_BUF_ERROR).
    const lzma_ret r = lzma_code(&s, input_eof_ ? LZMA_FINISH : LZMA_RUN);
    if (r == LZMA_STREAM_END) {
      finished_ = true;
    } else if (r != LZMA_OK) {
      fail(xz_error_text(r), s.avail_in);
    }
  }
  return capacity - s.avail_out;
}

std::size_t Decompressor::read_gzip(char* dst, std::size_t capacity) {
  z_stream& z = streams_->gz;
  z.next_out = reinterpret_cast<Bytef*>(dst);
  z.avail_out = static_cast<uInt>(std::min<std::size_t>(capacity, UINT_MAX));
  const uInt asked = z.avail_out;
  while (z.avail_out > 0 && !finished_) {
    if (z.avail_in == 0) {
      z.avail_in = static_cast<uInt>(fill_input());
      z.next_in = input_.data();
      if (z.avail_in == 0) {
        if (streams_->gz_member_open) fail("the file ends inside the compressed stream (truncated)", 0);
        finished_ = true;
        break;
      }
    }
    streams_->gz_member_open = true;
    const int r = inflate(&z, Z_NO_FLUSH);
    if (r == Z_STREAM_END) {
      streams_->gz_member_open = false;
      inflateReset(&z);  // another member may follow, as `cat a.gz b.gz` makes
    } else if (r != Z_OK) {
      fail(z.msg != nullptr ? z.msg : "compressed data is corrupt", z.avail_in);
    }
  }
  return asked - z.avail_out;
}

}  // namespace dl::can
