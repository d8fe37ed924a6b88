#include "io/zip.hpp"

#include <algorithm>
#include <cctype>
#include <unordered_map>

#include <libdeflate.h>
#include <zip.h>

#include "afm/error.hpp"
#include "io/format.hpp"

namespace afm::io::detail {

struct ZipArchive::Impl {
  zip_t* za = nullptr;
  std::unordered_map<std::string, zip_uint64_t> index;
};

bool ZipArchive::looks_like_zip(std::string_view b) {
  return b.size() >= 4 && b[0] == 'P' && b[1] == 'K' &&
         ((b[2] == 3 && b[3] == 4) || (b[2] == 5 && b[3] == 6));
}

ZipArchive::ZipArchive(std::string_view bytes, std::string file, std::uint64_t max_unpacked)
    : impl_(std::make_unique<Impl>()), file_(std::move(file)), max_unpacked_(max_unpacked) {
  zip_error_t err;
  zip_error_init(&err);
  zip_source_t* src = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &err);
  if (src == nullptr) {
    std::string msg = zip_error_strerror(&err);
    zip_error_fini(&err);
    throw ParseError(file_, {}, "zip: " + msg);
  }
  impl_->za = zip_open_from_source(src, ZIP_RDONLY, &err);
  if (impl_->za == nullptr) {
    std::string msg = zip_error_strerror(&err);
    zip_source_free(src);
    zip_error_fini(&err);
    throw ParseError(file_, {}, "zip: not a readable zip archive (" + msg + ")");
  }
  zip_error_fini(&err);
  // Deflate cannot exceed ~1032:1; allow that over the whole archive size.
  archive_bytes_ = bytes.size();
  max_entry_bytes_ = static_cast<std::uint64_t>(bytes.size()) * 1032u + 4096u;
  const zip_int64_t n = zip_get_num_entries(impl_->za, 0);
  for (zip_int64_t i = 0; i < n; ++i) {
    const char* name = zip_get_name(impl_->za, static_cast<zip_uint64_t>(i), 0);
    if (name == nullptr) continue;
    names_.emplace_back(name);
    impl_->index.emplace(name, static_cast<zip_uint64_t>(i));
  }
}

ZipArchive::~ZipArchive() {
  if (impl_ && impl_->za != nullptr) zip_discard(impl_->za);
}

bool ZipArchive::contains(const std::string& name) const { return impl_->index.count(name) > 0; }

std::optional<std::uint64_t> ZipArchive::size(const std::string& name) const {
  auto it = impl_->index.find(name);
  if (it == impl_->index.end()) return std::nullopt;
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat_index(impl_->za, it->second, 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE))
    return std::nullopt;
  return st.size;
}

std::optional<ZipArchive::Prefix> ZipArchive::read_prefix(const std::string& name,
                                                         std::uint64_t max_bytes) const {
  auto it = impl_->index.find(name);
  if (it == impl_->index.end()) return std::nullopt;
  FileLocation where;
  where.entry = "entry " + name;
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat_index(impl_->za, it->second, 0, &st) != 0 || !(st.valid & ZIP_STAT_SIZE)) {
    throw ParseError(file_, where, "zip: cannot read the entry's size");
  }
  // Checked before anything is allocated. Deflate cannot exceed ~1032:1, so neither the
  // entry's own compressed bytes nor the whole archive can hold more than that; a stored
  // entry holds exactly its compressed size.
  if (st.size > max_entry_bytes_) {
    throw ParseError(file_, where,
                     "zip: entry claims " + std::to_string(st.size) +
                         " bytes, more than the archive could hold");
  }
  if ((st.valid & ZIP_STAT_COMP_SIZE) && (st.valid & ZIP_STAT_COMP_METHOD)) {
    const std::uint64_t most =
        st.comp_method == ZIP_CM_STORE ? st.comp_size : st.comp_size * 1032u + 4096u;
    if (st.size > most) {
      throw ParseError(file_, where,
                       "zip: entry claims " + std::to_string(st.size) + " bytes, more than its " +
                           std::to_string(st.comp_size) + " compressed bytes can hold");
    }
  }
  const bool whole = st.size <= max_bytes;
  const std::uint64_t want = whole ? st.size : max_bytes;
  if (want > max_unpacked_) {
    throw_unpacked_limit(file_, where, "zip: the entry unpacks to " + std::to_string(st.size) + " bytes,",
                         max_unpacked_);
  }
  if (whole && (st.valid & ZIP_STAT_COMP_SIZE) && (st.valid & ZIP_STAT_COMP_METHOD) && (st.valid & ZIP_STAT_CRC) &&
      st.comp_method == ZIP_CM_DEFLATE && st.comp_size <= archive_bytes_ &&
      (!(st.valid & ZIP_STAT_ENCRYPTION_METHOD) || st.encryption_method == ZIP_EM_NONE)) {
    return inflate_whole(it->second, st.size, st.comp_size, st.crc, where);
  }
  zip_file_t* zf = zip_fopen_index(impl_->za, it->second, 0);
  if (zf == nullptr) {
    throw ParseError(file_, where,
                     std::string("zip: cannot open the entry (") + zip_strerror(impl_->za) + ")");
  }
  // A whole entry is read with one byte more than stated: an entry holding more than its
  // header says is caught, and reading to the end makes libzip check the CRC.
  Prefix out;
  out.stated_size = st.size;
  out.bytes.assign(static_cast<std::size_t>(want) + (whole ? 1 : 0), '\0');
  zip_int64_t got = zip_fread(zf, out.bytes.data(), out.bytes.size());
  std::string err = got < 0 ? zip_file_strerror(zf) : "";
  zip_fclose(zf);
  if (got < 0) throw ParseError(file_, where, "zip: entry corrupt (" + err + ")");
  if (whole && static_cast<std::uint64_t>(got) > st.size) {
    throw ParseError(file_, where,
                     "zip: entry holds more than the " + std::to_string(st.size) +
                         " bytes its header states");
  }
  out.bytes.resize(static_cast<std::size_t>(got));
  if (static_cast<std::uint64_t>(got) != want) {
    throw ParseError(file_, where,
                     "zip: entry truncated: " + std::to_string(got) + " of " +
                         std::to_string(want) + " bytes");
  }
  return out;
}

namespace {

struct DecompressorFree {
  void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
};

/// One libdeflate decompressor per thread (it holds ~32 kB of tables; reused across entries).
libdeflate_decompressor* decompressor() {
  thread_local std::unique_ptr<libdeflate_decompressor, DecompressorFree> d(libdeflate_alloc_decompressor());
  return d.get();
}

}  // namespace

// A whole deflated entry: its compressed bytes (libzip, ZIP_FL_COMPRESSED) inflated in one
// call by libdeflate into a buffer of the stated size, then the CRC-32 of the zip header
// checked. libdeflate inflates these entries 1.7x faster than zlib through libzip (JPK map
// channels, docs/performance.md). The same errors as libzip's path: more than stated,
// fewer than stated, a corrupt stream or a CRC mismatch.
ZipArchive::Prefix ZipArchive::inflate_whole(std::uint64_t index, std::uint64_t size, std::uint64_t comp_size,
                                           std::uint32_t crc, const FileLocation& where) const {
  zip_file_t* zf = zip_fopen_index(impl_->za, index, ZIP_FL_COMPRESSED);
  if (zf == nullptr) {
    throw ParseError(file_, where, std::string("zip: cannot open the entry (") + zip_strerror(impl_->za) + ")");
  }
  std::string packed(static_cast<std::size_t>(comp_size), '\0');
  const zip_int64_t got = zip_fread(zf, packed.data(), packed.size());
  std::string err = got < 0 ? zip_file_strerror(zf) : "";
  zip_fclose(zf);
  if (got < 0) throw ParseError(file_, where, "zip: entry corrupt (" + err + ")");
  packed.resize(static_cast<std::size_t>(got));
  Prefix out;
  out.stated_size = size;
  out.bytes.assign(static_cast<std::size_t>(size), '\0');
  std::size_t n = 0;
  const libdeflate_result r =
      libdeflate_deflate_decompress(decompressor(), packed.data(), packed.size(), out.bytes.data(), out.bytes.size(), &n);
  if (r == LIBDEFLATE_INSUFFICIENT_SPACE) {
    throw ParseError(file_, where, "zip: entry holds more than the " + std::to_string(size) + " bytes its header states");
  }
  if (r != LIBDEFLATE_SUCCESS) throw ParseError(file_, where, "zip: entry corrupt (Zlib error: data error)");
  if (n != size) {
    throw ParseError(file_, where,
                     "zip: entry truncated: " + std::to_string(n) + " of " + std::to_string(size) + " bytes");
  }
  if (libdeflate_crc32(0, out.bytes.data(), out.bytes.size()) != crc) {
    throw ParseError(file_, where, "zip: entry corrupt (CRC error)");
  }
  return out;
}

std::optional<std::string> ZipArchive::read_optional(const std::string& name) const {
  auto p = read_prefix(name, static_cast<std::uint64_t>(-1));
  if (!p) return std::nullopt;
  return std::move(p->bytes);
}

std::string ZipArchive::read(const std::string& name) const {
  auto r = read_optional(name);
  if (!r) {
    FileLocation where;
    where.entry = "entry " + name;
    throw ParseError(file_, where, "zip: entry missing from the archive");
  }
  return std::move(*r);
}

std::string first_local_entry_name(std::string_view b) {
  if (b.size() < 30 || b[0] != 'P' || b[1] != 'K' || b[2] != 3 || b[3] != 4) return {};
  // Local file header: the name length is the little-endian uint16 at offset 26, the name
  // follows the 30-byte fixed part (PKWARE APPNOTE 4.3.7).
  const auto len = static_cast<std::size_t>(static_cast<unsigned char>(b[26])) |
                   (static_cast<std::size_t>(static_cast<unsigned char>(b[27])) << 8);
  if (len == 0 || 30 + len > b.size()) return {};
  return std::string(b.substr(30, len));
}

bool is_zip_file_entry(std::string_view name, std::string_view extension) {
  if (name.empty() || name.back() == '/' || name.starts_with("__MACOSX/")) return false;
  if (name.size() < extension.size()) return false;
  const auto tail = name.substr(name.size() - extension.size());
  return std::equal(tail.begin(), tail.end(), extension.begin(), extension.end(), [](char a, char b) {
    return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
  });
}

int probe_zip_by_first_entry(std::string_view bytes, const std::string& file,
                             std::string_view extension, std::uint64_t max_entry_bytes,
                             const std::function<bool(std::string_view)>& looks_like,
                             int match_score, int unreadable_score) {
  try {
    ZipArchive zip(bytes, file);
    for (const auto& name : zip.names()) {
      if (!is_zip_file_entry(name, extension)) continue;
      const auto size = zip.size(name);
      if (!size || *size > max_entry_bytes) return 0;
      return looks_like(zip.read(name)) ? match_score : 0;
    }
  } catch (const Error&) {
    return is_zip_file_entry(first_local_entry_name(bytes), extension) ? unreadable_score : 0;
  }
  return 0;
}

}  // namespace afm::io::detail
