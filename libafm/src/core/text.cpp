// The core text module: the text check, file loading with gzip, byte counts for messages
// (core/text.hpp).
#include "core/text.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include <fmt/format.h>
#include <zlib.h>

#include "afm/io.hpp"

namespace afm::text {

namespace {

std::string gunzip(const std::string& in, const std::string& file, std::uint64_t limit) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) {
    throw ParseError(file, {}, "gzip: cannot initialise zlib");
  }
  // The buffer grows by doubling, but never past limit + 1 bytes: one byte more than the
  // limit shows that the data would exceed it, without holding more.
  const std::uint64_t cap = limit + 1;
  std::string out;
  out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(std::max<std::size_t>(in.size() * 4, 1 << 16), cap)));
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  int rc = Z_OK;
  while (true) {
    if (zs.total_out >= out.size()) {
      if (out.size() >= cap) {
        inflateEnd(&zs);
        throw_unpacked_limit(file, {}, "gzip: the file unpacks to", limit);
      }
      out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(std::uint64_t{out.size()} * 2, cap)));
    }
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + zs.total_out);
    zs.avail_out = static_cast<uInt>(std::min<std::size_t>(out.size() - zs.total_out, 1u << 30));
    rc = inflate(&zs, Z_NO_FLUSH);
    if (rc == Z_STREAM_END) {
      // Concatenated gzip members: go on while input remains.
      if (zs.avail_in > 0) {
        const auto done = zs.total_out;
        inflateReset(&zs);
        zs.total_out = done;
        continue;
      }
      break;
    }
    if (rc != Z_OK && rc != Z_BUF_ERROR) break;
    if (rc == Z_BUF_ERROR && zs.avail_in == 0) break;
  }
  const auto consumed = zs.total_in;
  const auto produced = zs.total_out;
  inflateEnd(&zs);
  if (rc != Z_STREAM_END) {
    FileLocation where;
    where.byte_offset = consumed;
    throw ParseError(file, where,
                     "gzip: compressed data truncated or corrupt (" + std::to_string(produced) +
                         " bytes decompressed before the error)");
  }
  if (produced > limit) throw_unpacked_limit(file, {}, "gzip: the file unpacks to", limit);
  out.resize(produced);
  return out;
}

}  // namespace

std::string describe_bytes(std::uint64_t bytes) {
  if (bytes >= (std::uint64_t{1} << 30) && bytes % (std::uint64_t{1} << 20) == 0)
    return fmt::format("{:g} GiB ({} bytes)", static_cast<double>(bytes) / (1 << 30), bytes);
  if (bytes >= (std::uint64_t{1} << 20) && bytes % (std::uint64_t{1} << 10) == 0)
    return fmt::format("{:g} MiB ({} bytes)", static_cast<double>(bytes) / (1 << 20), bytes);
  return fmt::format("{} bytes", bytes);
}

void throw_unpacked_limit(const std::string& file, FileLocation where, const std::string& what,
                          std::uint64_t limit) {
  throw ParseError(file, std::move(where),
                   fmt::format("{} more than the limit of {} on unpacked data per file (a decompression "
                               "bomb?); raise the limit with --max-unpacked (ReadOptions::max_unpacked_bytes)",
                               what, describe_bytes(limit)));
}

FileBytes read_file(const std::filesystem::path& path, const std::string& display, std::uint64_t max_unpacked) {
  FileBytes fb;
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) {
    throw ParseError(display, {}, "cannot open: no such file");
  }
  if (std::filesystem::is_directory(st)) {
    fb.is_directory = true;
    return fb;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ParseError(display, {}, std::string("cannot open: ") + std::strerror(errno));
  }
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) throw ParseError(display, {}, "cannot read: not a regular file");
  in.seekg(0);
  fb.bytes.resize(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(fb.bytes.data(), size)) {
    throw ParseError(display, {}, "cannot read the file");
  }
  if (fb.bytes.size() >= 2 && static_cast<unsigned char>(fb.bytes[0]) == 0x1f &&
      static_cast<unsigned char>(fb.bytes[1]) == 0x8b) {
    fb.bytes = gunzip(fb.bytes, display, max_unpacked);
    fb.gzip = true;
  }
  return fb;
}

std::string load_text(const std::string& path, std::string_view reader) {
  FileBytes fb = read_file(path, path, io::kDefaultMaxUnpackedBytes);
  if (fb.is_directory) {
    throw ParseError(path, {}, std::string(reader) + ": expected a file, found a folder");
  }
  return std::move(fb.bytes);
}

void require_text(std::string_view data, const std::string& file, std::string_view reader) {
  // memchr finds a NUL anywhere at memory speed; control characters are counted in the
  // first 64 KB only.
  if (const void* nul = std::memchr(data.data(), 0, data.size()); nul != nullptr) {
    FileLocation where;
    where.byte_offset = static_cast<std::size_t>(static_cast<const char*>(nul) - data.data());
    throw ParseError(file, where,
                     std::string(reader) + ": binary data (NUL byte); expected a text file");
  }
  std::size_t controls = 0;
  const std::size_t n = std::min<std::size_t>(data.size(), 1 << 16);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(data[i]);
    if (c < 0x20 && c != '\n' && c != '\r' && c != '\t' && c != '\f') ++controls;
  }
  if (n > 0 && controls * 20 > n) {
    throw ParseError(file, {}, std::string(reader) +
                                   ": binary data (control characters); expected a text file");
  }
}

}  // namespace afm::text
