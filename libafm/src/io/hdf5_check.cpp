// Structural checks of an HDF5 image before libhdf5 reads it (afmformats-h5 reader).
// libhdf5 1.10 trusts sizes inside version-0/1 structures, which carry no checksum, and
// fuzzing found it crashing on two of them: a global heap object claiming more bytes than
// its collection, and an attribute message whose datatype size runs past the message
// (NULL dereference in H5A__close, also reached by a name size that is not the name's
// length + 1); and leaking on a fill value message of an unknown version or a dataset
// without a layout message; and allocating without end on a local heap whose free list
// loops (H5HL__fl_deserialize). The walk below follows the layout of the HDF5 File
// Format Specification 3.0 (superblock II.A, object header IV.A.1.a, symbol table
// III.A/III.B/III.D, messages IV.A.2) and refuses every size or address that does not fit.
// Version-2/3 superblocks and version-2 object headers carry Jenkins checksums that
// libhdf5 verifies itself; for them only the global heaps are checked here.
#include "io/hdf5_check.hpp"

#include <cstring>
#include <map>
#include <set>
#include <vector>

#include <fmt/format.h>

#include "afm/error.hpp"

namespace afm::io::detail {

namespace {

constexpr const char* kReader = "afmformats HDF5 reader";
constexpr std::uint64_t kUndefined = ~std::uint64_t{0};

/// Little-endian unsigned integer of n bytes (n <= 8); the caller checked the bounds.
std::uint64_t le(std::string_view b, std::uint64_t at, std::size_t n) {
  std::uint64_t v = 0;
  for (std::size_t i = n; i-- > 0;) v = (v << 8) | static_cast<unsigned char>(b[static_cast<std::size_t>(at) + i]);
  return v;
}

std::uint64_t pad8(std::uint64_t n) { return (n + 7) / 8 * 8; }

class Walker {
 public:
  Walker(std::string_view b, std::size_t superblock, const std::string& file, const HeapObjects& heaps)
      : b_(b), base_(superblock), file_(file), heaps_(heaps) {}

  void run() {
    const std::uint64_t sb = base_;
    need(sb, 24, "superblock");
    const unsigned version = byte(sb + 8);
    if (version > 1) return;  // checksummed structures: libhdf5 verifies them
    O_ = byte(sb + 13);
    L_ = byte(sb + 14);
    if ((O_ != 2 && O_ != 4 && O_ != 8) || (L_ != 2 && L_ != 4 && L_ != 8)) {
      fail(sb + 13, fmt::format("superblock: size of offsets {} / lengths {}, expected 2, 4 or 8", O_, L_));
    }
    leaf_k_ = le(b_, sb + 16, 2);  // symbol table nodes hold at most 2 x leaf K entries
    tree_k_ = le(b_, sb + 18, 2);  // group B-tree nodes at most 2 x internal K children
    if (leaf_k_ == 0 || tree_k_ == 0) {
      fail(sb + 16, fmt::format("superblock: group leaf node K {} / internal node K {}, expected at least 1",
                                leaf_k_, tree_k_));
    }
    const std::uint64_t fields = sb + 24 + (version == 1 ? 4 : 0);
    need(fields, 4 * O_ + 2 * O_ + 24, "superblock");
    base_ = le(b_, fields, O_);  // addresses are relative to the base address
    if (base_ > b_.size()) fail(fields, fmt::format("superblock: base address {} is past the end", base_));
    const std::uint64_t root_entry = fields + 4 * O_;
    object(addr(root_entry + O_, "root group"), "root group", 0);
  }

 private:
  [[noreturn]] void fail(std::uint64_t at, const std::string& msg) const {
    FileLocation w;
    w.byte_offset = at;
    throw ParseError(file_, w, std::string(kReader) + ": corrupt HDF5 structure: " + msg);
  }
  void need(std::uint64_t at, std::uint64_t n, const std::string& what) const {
    if (at > b_.size() || n > b_.size() - at) {
      fail(at, fmt::format("{} ({} bytes at byte {}) runs past the end of the {}-byte file", what, n, at, b_.size()));
    }
  }
  unsigned byte(std::uint64_t at) const { return static_cast<unsigned char>(b_[static_cast<std::size_t>(at)]); }
  /// The absolute position of the address stored at `at` (kUndefined stays undefined).
  std::uint64_t addr(std::uint64_t at, const std::string& what) const {
    need(at, O_, what);
    const std::uint64_t a = le(b_, at, O_);
    const std::uint64_t undefined = O_ == 8 ? kUndefined : (std::uint64_t{1} << (8 * O_)) - 1;
    if (a == undefined) return kUndefined;
    if (a > b_.size() - base_) fail(at, fmt::format("{}: address {} is past the end of the file", what, a));
    return base_ + a;
  }

  /// An object header (version 1) and everything its messages point to.
  void object(std::uint64_t at, const std::string& what, int depth) {
    if (at == kUndefined) fail(at, what + ": undefined object header address");
    if (!visited_.insert(at).second) return;  // hard links may share an object
    if (depth > 32 || visited_.size() > 100000) fail(at, what + ": groups nested too deeply or too many objects");
    need(at, 16, what + " object header");
    if (b_.compare(static_cast<std::size_t>(at), 4, "OHDR") == 0) return;  // version 2: checksummed
    if (byte(at) != 1) fail(at, fmt::format("{}: object header version {}, expected 1", what, byte(at)));
    std::vector<std::pair<std::uint64_t, std::uint64_t>> blocks{{at + 16, le(b_, at + 8, 4)}};
    std::set<unsigned> types;
    for (std::size_t k = 0; k < blocks.size(); ++k) {
      if (k > 1000) fail(at, what + ": more than 1000 continuation blocks");
      const auto [start, size] = blocks[k];
      need(start, size, what + " object header block");
      std::uint64_t p = start;
      const std::uint64_t end = start + size;
      while (end - p >= 8) {
        const auto type = static_cast<unsigned>(le(b_, p, 2));
        const std::uint64_t msize = le(b_, p + 2, 2);
        if (msize > end - p - 8) {
          fail(p + 2, fmt::format("{}: message of type {:#x} claims {} bytes, {} are left in its header block", what,
                                  type, msize, end - p - 8));
        }
        // A shared message (flag bit 1) holds a reference, not the message itself.
        if ((byte(p + 4) & 0x02) == 0) message(type, p + 8, msize, what, depth, blocks);
        types.insert(type);
        p += 8 + msize;
      }
    }
    // A dataset (dataspace and datatype) needs its data layout message (IV.A.2.i); without
    // it libhdf5 1.10 fails in H5Dopen2 and leaks the filter pipeline it had decoded
    // (found by fuzzing: a layout message's type changed to 0xfff1).
    if (types.count(0x01) != 0 && types.count(0x03) != 0 && types.count(0x08) == 0)
      fail(at, what + ": a dataset (dataspace and datatype messages) without a data layout message");
  }

  void message(unsigned type, std::uint64_t p, std::uint64_t size, const std::string& what, int depth,
               std::vector<std::pair<std::uint64_t, std::uint64_t>>& blocks) {
    auto small = [&](std::uint64_t n) {
      if (size < n) fail(p, fmt::format("{}: message of type {:#x} has {} bytes, expected at least {}", what, type, size, n));
    };
    switch (type) {
      case 0x01: dataspace(p, size, what); break;
      case 0x03: datatype(p, size, what); break;
      case 0x05: version(p, size, what, "fill value", 1, 3); break;
      case 0x08: version(p, size, what, "data layout", 1, 4); break;
      case 0x0B: pipeline(p, size, what); break;
      case 0x0C: attribute(p, size, what); break;
      case 0x10: {  // continuation: address, length
        small(O_ + L_);
        const std::uint64_t a = addr(p, what + " continuation");
        const std::uint64_t n = le(b_, p + O_, L_);
        if (a == kUndefined) fail(p, what + ": continuation to an undefined address");
        need(a, n, what + " continuation block");
        blocks.emplace_back(a, n);
        break;
      }
      case 0x11: {  // symbol table: v1 B-tree, local heap
        small(2 * O_);
        const std::uint64_t tree = addr(p, what + " symbol table B-tree");
        const std::uint64_t heap = addr(p + O_, what + " symbol table heap");
        group_tree(tree, local_heap(heap, what), what, depth, 0);
        break;
      }
      default: break;
    }
  }

  /// The data segment (start, size) of a local heap (III.D): signature, version 0, a data
  /// segment inside the file and a free list inside the data segment.
  std::pair<std::uint64_t, std::uint64_t> local_heap(std::uint64_t at, const std::string& what) const {
    if (at == kUndefined) fail(at, what + ": undefined local heap address");
    need(at, 8 + 2 * L_ + O_, what + " local heap");
    if (b_.compare(static_cast<std::size_t>(at), 4, "HEAP") != 0) fail(at, what + ": no 'HEAP' signature");
    if (byte(at + 4) != 0) fail(at + 4, fmt::format("{}: local heap version {}, expected 0", what, byte(at + 4)));
    const std::uint64_t size = le(b_, at + 8, L_);
    const std::uint64_t data = addr(at + 8 + 2 * L_, what + " local heap data");
    if (data == kUndefined) fail(at, what + ": undefined local heap data address");
    need(data, size, what + " local heap data");
    free_list(at, data, size, what);
    return {data, size};
  }

  /// The free list of a local heap's data segment: per free block the offset of the next
  /// one (1 ends the list, as libhdf5 writes it; the spec's undefined value too) and the
  /// block's size, header included. libhdf5 1.10 follows the list without noticing a loop
  /// and allocates a node per step (H5HL__fl_deserialize: a block pointing to itself grew
  /// `afm inspect` past 8 GB, found by fuzzing). Each block must hold its 2L-byte header,
  /// lie inside the segment and not be met twice; so the list has at most size / 2L blocks.
  void free_list(std::uint64_t heap, std::uint64_t data, std::uint64_t size, const std::string& what) const {
    const std::uint64_t end_mark = L_ == 8 ? kUndefined : (std::uint64_t{1} << (8 * L_)) - 1;
    std::uint64_t block = le(b_, heap + 8 + L_, L_);
    std::uint64_t field = heap + 8 + L_;  // where the current offset was read
    std::set<std::uint64_t> seen;
    std::uint64_t total = 0;
    while (block != 1 && block != end_mark) {
      if (block >= size || size - block < 2 * L_) {
        fail(field, fmt::format("{}: local heap free block at offset {} is outside its {}-byte data segment", what,
                                block, size));
      }
      if (!seen.insert(block).second) {
        fail(field, fmt::format("{}: local heap free list returns to offset {} (a loop)", what, block));
      }
      const std::uint64_t at = data + block;
      const std::uint64_t bytes = le(b_, at + L_, L_);
      if (bytes < 2 * L_ || bytes > size - block || bytes > size - total) {
        fail(at + L_, fmt::format("{}: local heap free block at offset {} claims {} bytes ({} to {} fit)", what,
                                  block, bytes, 2 * L_, size - block));
      }
      total += bytes;
      field = at;
      block = le(b_, at, L_);
    }
  }

  /// A node of a group's version-1 B-tree (III.A.1): signature, type 0, at most 2K entries,
  /// each key a name in the group's local heap, each child a node of the level below.
  void group_tree(std::uint64_t at, std::pair<std::uint64_t, std::uint64_t> heap, const std::string& what,
                  int depth, int level_guard, int expect_level = -1) {
    if (at == kUndefined) return;  // an empty group
    if (level_guard > 64 || !trees_.insert(at).second) fail(at, what + ": B-tree loops or is too deep");
    need(at, 8 + 2 * O_, what + " B-tree node");
    if (b_.compare(static_cast<std::size_t>(at), 4, "TREE") != 0) fail(at, what + ": no 'TREE' signature");
    if (byte(at + 4) != 0) fail(at + 4, fmt::format("{}: B-tree node type {}, expected 0 (group)", what, byte(at + 4)));
    const unsigned level = byte(at + 5);
    if (expect_level >= 0 && level != static_cast<unsigned>(expect_level))
      fail(at + 5, fmt::format("{}: B-tree node of level {} below a node of level {}", what, level, expect_level + 1));
    const std::uint64_t entries = le(b_, at + 6, 2);
    if (entries > 2 * tree_k_)
      fail(at + 6, fmt::format("{}: B-tree node with {} entries, at most 2K = {}", what, entries, 2 * tree_k_));
    addr(at + 8, what + " B-tree left sibling");
    addr(at + 8 + O_, what + " B-tree right sibling");
    const std::uint64_t first = at + 8 + 2 * O_;
    need(first, (entries + 1) * L_ + entries * O_, what + " B-tree node");
    for (std::uint64_t i = 0; i <= entries; ++i) heap_name(first + i * (L_ + O_), heap, what + " B-tree key");
    for (std::uint64_t i = 0; i < entries; ++i) {
      const std::uint64_t child = addr(first + L_ + i * (L_ + O_), what + " B-tree child");
      if (level > 0) group_tree(child, heap, what, depth, level_guard + 1, static_cast<int>(level) - 1);
      else symbol_node(child, heap, what, depth);
    }
  }

  /// The NUL-terminated name at the heap offset stored at `at` (L bytes).
  std::string heap_name(std::uint64_t at, std::pair<std::uint64_t, std::uint64_t> heap, const std::string& what) const {
    const std::uint64_t offset = le(b_, at, L_);
    if (offset >= heap.second)
      fail(at, fmt::format("{}: name offset {} is outside its {}-byte heap", what, offset, heap.second));
    const std::string_view rest = b_.substr(static_cast<std::size_t>(heap.first + offset),
                                            static_cast<std::size_t>(heap.second - offset));
    const std::size_t len = rest.find('\0');
    if (len == std::string_view::npos) fail(at, what + ": name not terminated inside its heap");
    return std::string(rest.substr(0, len));
  }

  /// A symbol table node (III.B): signature, version 1, at most 2K entries (III.C), each a
  /// link name in the heap and an object header.
  void symbol_node(std::uint64_t at, std::pair<std::uint64_t, std::uint64_t> heap, const std::string& what,
                   int depth) {
    if (at == kUndefined) fail(at, what + ": undefined symbol table node");
    need(at, 8, what + " symbol table node");
    if (b_.compare(static_cast<std::size_t>(at), 4, "SNOD") != 0) fail(at, what + ": no 'SNOD' signature");
    if (byte(at + 4) != 1) fail(at + 4, fmt::format("{}: symbol table node version {}, expected 1", what, byte(at + 4)));
    const std::uint64_t n = le(b_, at + 6, 2);
    if (n > 2 * leaf_k_)
      fail(at + 6, fmt::format("{}: symbol table node with {} entries, at most 2K = {}", what, n, 2 * leaf_k_));
    const std::uint64_t entry = 2 * O_ + 24;
    need(at + 8, n * entry, what + " symbol table node");
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::uint64_t e = at + 8 + i * entry;
      const std::string name = (what == "root group" ? "/" : what + "/") + heap_name(e, heap, what + " link");
      object(addr(e + O_, name), name, depth + 1);
    }
  }

  /// A message whose first byte is its version (fill value IV.A.2.f, data layout IV.A.2.i,
  /// filter pipeline IV.A.2.l). libhdf5 1.10 refuses other versions itself, but H5Dopen2
  /// then leaks what it had decoded before (found by fuzzing: a fill value message of
  /// version 0 leaked 128 bytes per file, allocated under H5D__layout_oh_read).
  void version(std::uint64_t p, std::uint64_t size, const std::string& what, const char* message, unsigned low,
               unsigned high) const {
    if (size < 1) fail(p, fmt::format("{}: empty {} message", what, message));
    const unsigned v = byte(p);
    if (v < low || v > high)
      fail(p, fmt::format("{}: {} message version {}, expected {} to {}", what, message, v, low, high));
  }

  /// Filter pipeline message (IV.A.2.l): at most 32 filters, each with its reserved flag
  /// bits zero (bit 0, optional, is the only one defined), its name NUL-terminated inside
  /// the name length (version 1: a multiple of 8) and its client data values (4 bytes
  /// each, version 1 padded to an even count) inside the message. libhdf5 1.10 decodes
  /// the counts without comparing them to the message (found by fuzzing: a fletcher32
  /// filter with flags 0xfff6 and 65535 client data values in a 56-byte message, after
  /// which libhdf5 lost a 56-byte block in the fuzzer).
  void pipeline(std::uint64_t p, std::uint64_t size, const std::string& what) const {
    version(p, size, what, "filter pipeline", 1, 2);
    const unsigned v = byte(p);
    const std::uint64_t head = v == 1 ? 8 : 2;
    if (size < head) fail(p, fmt::format("{}: filter pipeline message of {} bytes", what, size));
    const unsigned n = byte(p + 1);
    if (n > 32) fail(p + 1, fmt::format("{}: filter pipeline of {} filters, at most 32", what, n));
    const std::uint64_t end = p + size;
    std::uint64_t q = p + head;
    for (unsigned i = 0; i < n; ++i) {
      auto short_by = [&](std::uint64_t at, std::uint64_t bytes) {
        if (bytes > end - at)
          fail(at, fmt::format("{}: filter {} of the pipeline runs past its {}-byte message", what, i, size));
      };
      short_by(q, 2);
      const std::uint64_t id = le(b_, q, 2);
      const bool named = v == 1 || id >= 256;
      short_by(q, named ? 8 : 6);
      const std::uint64_t name = named ? le(b_, q + 2, 2) : 0;
      const std::uint64_t at = named ? q + 4 : q + 2;
      const std::uint64_t flags = le(b_, at, 2), values = le(b_, at + 2, 2);
      if ((flags & ~std::uint64_t{1}) != 0)
        fail(at, fmt::format("{}: filter {} (id {}) has flags {:#06x}, only bit 0 is defined", what, i, id, flags));
      if (v == 1 && name % 8 != 0)
        fail(q + 2, fmt::format("{}: filter {} name length {} is not a multiple of 8", what, i, name));
      q = at + 4;
      short_by(q, name);
      if (name > 0 && b_.substr(static_cast<std::size_t>(q), static_cast<std::size_t>(name)).find('\0') == std::string_view::npos)
        fail(q, fmt::format("{}: filter {} name is not NUL-terminated inside its {} bytes", what, i, name));
      q += name;
      const std::uint64_t data = 4 * (values + (v == 1 ? values % 2 : 0));
      if (data > end - q) {
        fail(at + 2, fmt::format("{}: filter {} (id {}) claims {} client data values, {} bytes are left in its message",
                                 what, i, id, values, end - q));
      }
      q += data;
    }
  }

  /// Dataspace message (IV.A.2.b); returns the number of elements (1 for scalar).
  std::uint64_t dataspace(std::uint64_t p, std::uint64_t size, const std::string& what) const {
    if (size < 8) fail(p, what + ": dataspace message shorter than 8 bytes");
    const unsigned version = byte(p), rank = byte(p + 1), flags = byte(p + 2);
    if (version < 1 || version > 2) fail(p, fmt::format("{}: dataspace version {}, expected 1 or 2", what, version));
    if (rank > 32) fail(p + 1, fmt::format("{}: dataspace of rank {}, at most 32 allowed", what, rank));
    const std::uint64_t head = version == 1 ? 8 : 4;
    const std::uint64_t dims = (flags & 1) ? 2u * rank : rank;
    if (head + dims * L_ > size) fail(p, fmt::format("{}: dataspace of rank {} does not fit its {} bytes", what, rank, size));
    if (version == 2 && byte(p + 3) == 2) return 0;  // null dataspace
    std::uint64_t n = 1;
    for (unsigned i = 0; i < rank; ++i) {
      const std::uint64_t d = le(b_, p + head + i * L_, L_);
      if (d != 0 && n > (std::uint64_t{1} << 62) / d) fail(p, what + ": dataspace has more than 2^62 elements");
      n *= d;
    }
    return n;
  }

  /// Attribute message (IV.A.2.m): name, datatype and dataspace must fit the message, and
  /// so must the data they describe.
  void attribute(std::uint64_t p, std::uint64_t size, const std::string& what) const {
    if (size < 8) fail(p, what + ": attribute message shorter than 8 bytes");
    const unsigned version = byte(p);
    if (version < 1 || version > 3) fail(p, fmt::format("{}: attribute message version {}, expected 1 to 3", what, version));
    const std::uint64_t name = le(b_, p + 2, 2), dt = le(b_, p + 4, 2), ds = le(b_, p + 6, 2);
    const std::uint64_t head = version == 3 ? 9 : 8;
    auto padded = [&](std::uint64_t n) { return version == 1 ? pad8(n) : n; };
    const std::uint64_t need_bytes = head + padded(name) + padded(dt) + padded(ds);
    if (need_bytes > size) {
      fail(p + 2, fmt::format("{}: attribute message: name ({} bytes), datatype ({}) and dataspace ({}) do not fit "
                              "its {} bytes",
                              what, name, dt, ds, size));
    }
    if (name == 0 || b_[static_cast<std::size_t>(p + head + name - 1)] != '\0') {
      fail(p + head, what + ": attribute name is not NUL-terminated");
    }
    // The stored size must be the name's length + 1: libhdf5 1.10 checks that too
    // (HDFFV-10588), but then dereferences NULL in H5A__close (found by fuzzing).
    if (const std::size_t len = b_.substr(static_cast<std::size_t>(p + head), name).find('\0'); len + 1 != name) {
      fail(p + 2, fmt::format("{}: attribute name of {} bytes stored with a size of {}", what, len + 1, name));
    }
    // Version 2/3 flags: bit 0 the datatype, bit 1 the dataspace is a shared reference.
    if (version >= 2 && (byte(p + 1) & 0x03) != 0) return;
    const std::uint64_t dt_at = p + head + padded(name);
    if (dt < 8) fail(dt_at, fmt::format("{}: attribute datatype of {} bytes, expected at least 8", what, dt));
    const unsigned cls = byte(dt_at) & 0x0F, dt_version = byte(dt_at) >> 4;
    if (cls > 10 || dt_version < 1 || dt_version > 4) {
      fail(dt_at, fmt::format("{}: attribute datatype class {} version {} is not valid", what, cls, dt_version));
    }
    datatype(dt_at, dt, what + " attribute");
    const std::uint64_t element = le(b_, dt_at + 4, 4);
    const std::uint64_t ds_at = dt_at + padded(dt);
    const std::uint64_t count = dataspace(ds_at, ds, what + " attribute");
    const std::uint64_t data = size - need_bytes;
    if (element != 0 && count > data / element) {
      fail(ds_at, fmt::format("{}: attribute data of {} x {} bytes does not fit the {} bytes left in its message", what,
                              count, element, data));
    }
    if ((byte(dt_at) & 0x0F) == 9) vlen_references(p + need_bytes, count, what);
  }

  /// The data of a variable-length attribute: per element a length (4 bytes), a global
  /// heap collection address and an object index (4 bytes). Each non-empty one must name an
  /// object that its collection holds: libhdf5 1.10 indexes the collection's object table
  /// with the stored index unchecked (H5HG_read: SEGV on an index past the table, found
  /// by fuzzing).
  void vlen_references(std::uint64_t at, std::uint64_t count, const std::string& what) const {
    const std::uint64_t element = 4 + O_ + 4;
    for (std::uint64_t i = 0; i < count; ++i, at += element) {
      need(at, element, what + " attribute vlen reference");
      if (le(b_, at, 4) == 0) continue;  // an empty sequence refers to nothing
      const std::uint64_t heap = addr(at + 4, what + " attribute vlen reference");
      const std::uint64_t index = le(b_, at + 4 + O_, 4);
      const auto it = heaps_.find(heap);
      if (it == heaps_.end() || it->second.count(index) == 0) {
        fail(at + 4, fmt::format("{}: attribute element {} refers to object {} of a global heap at byte {}, "
                                 "which holds no such object", what, i, index, heap));
      }
    }
  }

  /// Datatype message (IV.A.2.d): a fixed- or floating-point number's bit fields must lie
  /// inside its size, and the size must be one a number can have (1 to 16 bytes). libhdf5
  /// converts such a type bit by bit (H5T__bit_find), and a precision of thousands of bits
  /// made one 200 kB file take 40 s of CPU (found by fuzzing).
  /// A variable-length type (class 9) holds its base type: checked the same way, since
  /// libhdf5 converts a vlen string's characters through it.
  void datatype(std::uint64_t p, std::uint64_t size, const std::string& what, int depth = 0) const {
    if (size < 8) fail(p, fmt::format("{}: datatype message of {} bytes, expected at least 8", what, size));
    const unsigned cls = byte(p) & 0x0F;
    if (cls == 9) {
      if (depth > 8) fail(p, what + ": variable-length datatypes nested more than 8 deep");
      datatype(p + 8, size - 8, what, depth + 1);
      return;
    }
    if (cls > 1) return;  // of the others, only the numeric classes carry bit fields
    const std::uint64_t element = le(b_, p + 4, 4);
    const std::uint64_t props = cls == 0 ? 4 : 12;
    if (size < 8 + props) fail(p, fmt::format("{}: numeric datatype message of {} bytes, expected {}", what, size, 8 + props));
    const std::uint64_t offset = le(b_, p + 8, 2), precision = le(b_, p + 10, 2);
    if (element < 1 || element > 16 || precision < 1 || offset + precision > 8 * element) {
      fail(p + 4, fmt::format("{}: numeric datatype of {} bytes with {} bits at bit offset {} (expected 1 to 16 "
                              "bytes holding its bits)", what, element, precision, offset));
    }
    if (cls == 1) {
      const unsigned eloc = byte(p + 12), esize = byte(p + 13), mloc = byte(p + 14), msize = byte(p + 15);
      if (esize < 1 || msize < 1 || eloc + esize > precision || mloc + msize > precision)
        fail(p + 12, fmt::format("{}: floating-point datatype fields (exponent {}+{}, mantissa {}+{}) outside its {} bits",
                                 what, eloc, esize, mloc, msize, precision));
    }
  }

  std::string_view b_;
  std::uint64_t base_;
  const std::string& file_;
  const HeapObjects& heaps_;
  std::size_t O_ = 8, L_ = 8;
  std::uint64_t leaf_k_ = 4, tree_k_ = 16;
  std::set<std::uint64_t> visited_, trees_;
};

}  // namespace

HeapObjects check_global_heaps(std::string_view b, std::size_t superblock, const std::string& file) {
  HeapObjects objects;
  std::size_t L = 8;  // "size of lengths" from the superblock
  if (superblock + 15 <= b.size()) {
    const auto version = static_cast<unsigned char>(b[superblock + 8]);
    L = static_cast<unsigned char>(b[version <= 1 ? superblock + 14 : superblock + 10]);
  }
  if (L != 2 && L != 4 && L != 8) {
    FileLocation w;
    w.byte_offset = superblock;
    throw ParseError(file, w, fmt::format("{}: superblock: size of lengths is {}, expected 2, 4 or 8", kReader, L));
  }
  const std::size_t header = 8 + L, obj_header = 8 + L;
  for (std::size_t pos = b.find("GCOL"); pos != std::string_view::npos; pos = b.find("GCOL", pos + 1)) {
    if (pos + header > b.size() || b[pos + 4] != 1) continue;  // not a version-1 collection
    auto fail = [&](std::size_t at, const std::string& msg) {
      FileLocation w;
      w.byte_offset = at;
      w.entry = fmt::format("global heap at byte {}", pos);
      throw ParseError(file, w, std::string(kReader) + ": corrupt global heap: " + msg);
    };
    const std::uint64_t size = le(b, pos + 8, L);
    if (size < header || size > b.size() - pos) {
      fail(pos + 8, fmt::format("the collection claims {} bytes, {} are left in the file", size, b.size() - pos));
    }
    const std::size_t end = pos + static_cast<std::size_t>(size);
    std::size_t p = pos + header;
    while (p < end) {
      if (p + obj_header > end) break;  // too small for an object: free space
      const std::uint64_t index = le(b, p, 2);
      const std::uint64_t osize = le(b, p + 8, L);
      if (osize > end - p) {
        fail(p + 8, fmt::format("object {} claims {} bytes, {} are left in its collection", index, osize, end - p));
      }
      const std::uint64_t need = index > 0 ? obj_header + ((osize + 7) / 8) * 8 : osize;
      if (need < obj_header || need > end - p) {
        fail(p + 8, fmt::format("object {} of {} bytes does not fit its collection", index, osize));
      }
      if (index > 0) objects[pos].insert(index);  // index 0: the free space
      p += static_cast<std::size_t>(need);
    }
  }
  return objects;
}

void check_hdf5_structure(std::string_view bytes, std::size_t superblock, const std::string& file) {
  const HeapObjects heaps = check_global_heaps(bytes, superblock, file);
  Walker(bytes, superblock, file, heaps).run();
}

}  // namespace afm::io::detail
