// decompress.hpp — xz and gzip logs decoded as they are read, for the candump reader.
//
// Design note. Loggers compress their logs and a pipe or a misnamed file must read the same, so
// the format is told by the first bytes (xz: FD 37 7A 58 5A 00, gzip: 1F 8B), never by the
// name. Those bytes are the ones the caller already read into its own buffer: they are handed
// over as `head`, so nothing is put back or seeked and standard input works. Formats we know but
// do not read (zstd, bzip2, lz4) are named, so such a log fails with one clear message instead
// of a line of binary garbage per block.
//
// Memory is one input buffer plus the decoder's own state, whatever the file's length: gzip's
// window is 32 KiB; xz's dictionary is what the encoder chose (64 MiB at -9), capped at
// max_xz_memory_bytes so a crafted header cannot ask for more. Concatenated xz streams and gzip
// members (`cat a.gz b.gz`) read as one, as xz -dc and gzip -dc read them.
//
// A corrupt or truncated stream ends the output where it was found; error() then says what and
// at which compressed byte. Both formats check their CRC at the end of a block or member, after
// its bytes were handed out: bytes of a damaged block can come out before the check that names
// the damage fails.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace dl::can {

enum class Compression { none, xz, gzip, zstd, bzip2, lz4 };

// Up to 256 MiB for an xz dictionary: xz -9e needs 65 MiB, so every preset reads.
inline constexpr std::uint64_t max_xz_memory_bytes = 256ULL << 20;

// What the first bytes of a file say; `none` for anything else (a text log, or too few bytes).
[[nodiscard]] Compression sniff_compression(std::string_view head) noexcept;
[[nodiscard]] const char* compression_name(Compression kind) noexcept;
[[nodiscard]] constexpr bool is_readable(Compression kind) noexcept {
  return kind == Compression::xz || kind == Compression::gzip;
}

class Decompressor {
 public:
  // `head`: the bytes already read from `file`, the start of the stream; `kind` must be
  // readable. `input_bytes` sizes the compressed-input buffer.
  Decompressor(Compression kind, std::FILE* file, std::string_view head, std::size_t input_bytes);
  ~Decompressor();
  Decompressor(const Decompressor&) = delete;
  Decompressor& operator=(const Decompressor&) = delete;

  // Decodes up to `capacity` bytes into `dst`, reading `file` as needed. Returns the count;
  // 0 only at the end of the stream, clean or not.
  std::size_t read(char* dst, std::size_t capacity);
  // Empty after a clean end; else what went wrong, e.g. "xz: compressed data is corrupt at
  // compressed byte 4096".
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

 private:
  struct Streams;  // the lzma_stream or z_stream, kept out of this header (liblzma, zlib are PRIVATE)

  std::size_t fill_input();
  std::size_t read_xz(char* dst, std::size_t capacity);
  std::size_t read_gzip(char* dst, std::size_t capacity);
  void fail(const std::string& what, std::size_t unread_input);

  Compression kind_;
  std::FILE* file_;
  std::vector<unsigned char> input_;
  std::uint64_t input_read_ = 0;  // compressed bytes taken from the file so far
  bool input_eof_ = false;
  bool finished_ = false;
  std::string error_;
  std::unique_ptr<Streams> streams_;
};

}  // namespace dl::can
