// Internal: a small read-only view of a zip archive held in memory (libzip), for the JPK
// archives, AFM Workshop mapping zips and Chiaro zips. Every entry size is checked, before
// anything is allocated, against the limit on unpacked bytes and against what its
// compressed bytes (and the archive's real size) can hold at deflate's maximum ratio, so a
// lying header cannot make us allocate gigabytes.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "afm/error.hpp"
#include "afm/io.hpp"

namespace afm::io::detail {

class ZipArchive {
 public:
  /// Opens the archive in `bytes` (which must outlive this object). `file` names it in
  /// errors; no entry may unpack to more than `max_unpacked` bytes. Throws ParseError when
  /// it is not a readable zip.
  ZipArchive(std::string_view bytes, std::string file,
             std::uint64_t max_unpacked = kDefaultMaxUnpackedBytes);
  ~ZipArchive();
  ZipArchive(const ZipArchive&) = delete;
  ZipArchive& operator=(const ZipArchive&) = delete;

  /// Whether the bytes start like a zip archive (local file header magic).
  static bool looks_like_zip(std::string_view bytes);

  /// Entry names, in archive order.
  const std::vector<std::string>& names() const { return names_; }
  bool contains(const std::string& name) const;
  /// Uncompressed size the archive claims for an entry, or nullopt if absent.
  std::optional<std::uint64_t> size(const std::string& name) const;
  /// Reads one entry whole. Throws ParseError naming the entry when it is absent
  /// (unless optional), truncated or corrupt, claims more than its compressed bytes can
  /// hold, or more than the limit on unpacked bytes.
  std::string read(const std::string& name) const;
  std::optional<std::string> read_optional(const std::string& name) const;

  /// The first bytes of an entry, at most `max_bytes` (the rest is never unpacked, and its
  /// CRC is then not checked); `stated_size` is what the archive claims for the whole.
  struct Prefix {
    std::string bytes;
    std::uint64_t stated_size = 0;
  };
  std::optional<Prefix> read_prefix(const std::string& name, std::uint64_t max_bytes) const;

  const std::string& file() const { return file_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<std::string> names_;
  std::string file_;
  /// A whole deflated entry inflated by libdeflate (read_prefix with the whole entry).
  Prefix inflate_whole(std::uint64_t index, std::uint64_t size, std::uint64_t comp_size, std::uint32_t crc,
                       const FileLocation& where) const;
  std::uint64_t archive_bytes_ = 0;
  std::uint64_t max_entry_bytes_ = 0;
  std::uint64_t max_unpacked_ = kDefaultMaxUnpackedBytes;
};

/// The name of the first entry in the zip's first local file header (readable even when
/// the archive is truncated and libzip cannot open it), or empty.
std::string first_local_entry_name(std::string_view bytes);

/// Whether a zip entry name is a file ending in `extension` (case-insensitive, e.g.
/// ".csv"), not a directory and not macOS resource-fork metadata (__MACOSX/).
bool is_zip_file_entry(std::string_view name, std::string_view extension);

/// Probe score of a zip archive by its first entry ending in `extension`:
/// `match_score` when that entry's content satisfies `looks_like`, 0 when it does not, when
/// it claims more than `max_entry_bytes` or when there is none; when the archive cannot be
/// opened (e.g. truncated), `unreadable_score` if its first local entry has the extension
/// (so that opening it reports the zip error instead of "format not recognised"), else 0.
/// `bytes` must start like a zip (ZipArchive::looks_like_zip).
int probe_zip_by_first_entry(std::string_view bytes, const std::string& file,
                             std::string_view extension, std::uint64_t max_entry_bytes,
                             const std::function<bool(std::string_view)>& looks_like,
                             int match_score, int unreadable_score);

}  // namespace afm::io::detail
