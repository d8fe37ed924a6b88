// The format registry, file loading (with gzip), detection and the public read API.
#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include <zlib.h>

#include "afm/error.hpp"
#include "afm/io.hpp"
#include "io/format.hpp"
#include "io/text.hpp"

namespace afm::io::detail {

const std::vector<Format>& registry() {
  // Add a format: one line here, its probe and opener in its own source file.
  static const std::vector<Format> formats = {
      {"native", "libafm native curve text (# afm-curve: 1)", probe_native, open_native},
      {"jpk-text", "JPK Data Processing TEXT EXPORT (.txt, .txt.gz)", probe_jpk_text, open_jpk_text},
      {"nanoscope-text", "Bruker Nanoscope Analysis ASCII force export", probe_nanoscope_text, open_nanoscope_text},
      {"delimited", "generic delimited table, mapped with --columns", probe_delimited, open_delimited},
      {"ibw", "Asylum Research Igor binary wave v5 (.ibw), also per-point force-map export folders", probe_ibw, open_ibw},
      {"nanoscope", "Bruker/Veeco NanoScope force file (.spm, .000): single curves and force volumes", probe_nanoscope, open_nanoscope},
      {"park-tiff", "Park Systems TIFF with spectroscopy (tags 50438/50439)", probe_park_tiff, open_park_tiff},
      {"afm-workshop", "AFM Workshop force-distance CSV", probe_afm_workshop, open_afm_workshop},
      {"afm-workshop-map", "AFM Workshop mapping zip (one CSV per point)", probe_afm_workshop_map, open_afm_workshop_map},
      {"ntmdt-text", "NT-MDT Nova text export (3 columns, decimal commas)", probe_ntmdt_text, open_ntmdt_text},
      {"chiaro", "Optics11 Chiaro indentation text (or a zip of it)", probe_chiaro, open_chiaro},
      {"afmformats-tab", "afmformats .tab export", probe_afmformats_tab, open_afmformats_tab},
      {"afmformats-h5", "afmformats HDF5 export", probe_afmformats_h5, open_afmformats_h5},
      {"jpk", "JPK archive: .jpk-force, .jpk-force-map, .jpk-qi-data, .jpk-qi-series", probe_jpk, open_jpk},
  };
  return formats;
}

namespace {

std::string gunzip(const std::string& in, const std::string& file) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) {
    throw ParseError(file, {}, "gzip: cannot initialise zlib");
  }
  std::string out;
  out.resize(std::max<std::size_t>(in.size() * 4, 1 << 16));
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  int rc = Z_OK;
  while (true) {
    if (zs.total_out >= out.size()) out.resize(out.size() * 2);
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + zs.total_out);
    zs.avail_out = static_cast<uInt>(out.size() - zs.total_out);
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
  out.resize(produced);
  return out;
}

}  // namespace

std::shared_ptr<FileData> load_file(const std::filesystem::path& path) {
  auto fd = std::make_shared<FileData>();
  fd->path = path;
  fd->display = path.string();
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) {
    throw ParseError(fd->display, {}, "cannot open: no such file");
  }
  if (std::filesystem::is_directory(st)) {
    fd->is_directory = true;
    return fd;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw ParseError(fd->display, {}, std::string("cannot open: ") + std::strerror(errno));
  }
  in.seekg(0, std::ios::end);
  const auto size = in.tellg();
  if (size < 0) throw ParseError(fd->display, {}, "cannot read: not a regular file");
  in.seekg(0);
  fd->bytes.resize(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(fd->bytes.data(), size)) {
    throw ParseError(fd->display, {}, "cannot read the file");
  }
  if (fd->bytes.size() >= 2 && static_cast<unsigned char>(fd->bytes[0]) == 0x1f &&
      static_cast<unsigned char>(fd->bytes[1]) == 0x8b) {
    fd->bytes = gunzip(fd->bytes, fd->display);
    fd->gzip = true;
  }
  return fd;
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

VectorReader::VectorReader(std::string format, std::vector<ForceCurve> curves,
                           const ReadOptions& opts)
    : format_(std::move(format)), curves_(std::move(curves)) {
  for (auto& c : curves_) c.apply(opts.overrides);
}

std::optional<ForceCurve> VectorReader::next() {
  if (pos_ >= curves_.size()) return std::nullopt;
  return std::move(curves_[pos_++]);
}

}  // namespace afm::io::detail

namespace afm::io {

using detail::FileData;
using detail::registry;

namespace {

const detail::Format& choose(const FileData& fd, const std::string& forced) {
  const auto& reg = registry();
  if (!forced.empty()) {
    for (const auto& f : reg) {
      if (f.name == forced) return f;
    }
    std::string names;
    for (const auto& f : reg) names += (names.empty() ? "" : ", ") + f.name;
    throw InvalidArgument("unknown format '" + forced + "' (known: " + names + ")");
  }
  if (!fd.is_directory && fd.bytes.empty()) {
    throw ParseError(fd.display, {}, "empty file");
  }
  const detail::Format* best = nullptr;
  int best_score = 0;
  for (const auto& f : reg) {
    const int s = f.probe(fd);
    if (s > best_score) {
      best_score = s;
      best = &f;
    }
  }
  if (best == nullptr) {
    if (fd.is_directory) {
      throw ParseError(fd.display, {}, "is a directory, not a curve file (give the files in it)");
    }
    throw UnsupportedFormat(fd.display +
                            ": format not recognised (no reader matched its content; "
                            "use --format to force one, or --columns for a generic table)");
  }
  return *best;
}

}  // namespace

std::unique_ptr<CurveReader> open(const std::filesystem::path& path, const ReadOptions& options) {
  auto fd = detail::load_file(path);
  const auto& f = choose(*fd, options.format);
  if (!fd->is_directory && fd->bytes.empty()) throw ParseError(fd->display, {}, "empty file");
  return f.open(fd, options);
}

std::vector<ForceCurve> read_all(const std::filesystem::path& path, const ReadOptions& options) {
  auto reader = open(path, options);
  std::vector<ForceCurve> out;
  while (auto c = reader->next()) out.push_back(std::move(*c));
  return out;
}

std::string detect_format(const std::filesystem::path& path) {
  auto fd = detail::load_file(path);
  return choose(*fd, {}).name;
}

std::vector<FormatInfo> formats() {
  std::vector<FormatInfo> out;
  for (const auto& f : registry()) out.push_back({f.name, f.description});
  return out;
}

}  // namespace afm::io
