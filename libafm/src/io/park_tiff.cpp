// Placeholder until the reader lands (same branch, next commits).
#include "afm/error.hpp"
#include "io/format.hpp"
namespace afm::io::detail {
int probe_park_tiff(const FileData&) { return 0; }
std::unique_ptr<CurveReader> open_park_tiff(std::shared_ptr<const FileData>, const ReadOptions&) {
  throw UnsupportedFormat("park_tiff reader not implemented yet");
}
}  // namespace afm::io::detail
