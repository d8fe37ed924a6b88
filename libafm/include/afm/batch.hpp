// Reading many files as a batch: one bad file (or one bad curve) is recorded with its
// message and the batch goes on, so that it never costs the results of the good ones.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "afm/curve.hpp"
#include "afm/io.hpp"

namespace afm::io {

/// One file's (or one curve's) failure in a batch. `file` names the file, with
/// " (curve N)" when a single curve of it failed after reading.
struct FileError {
  std::string file;
  std::string message;
};

/// Reads every curve of one opened reader, calling `on_curve(index, curve)`. A curve that
/// fails to read is recorded in `errors` under `file` and reading goes on while the reader
/// can continue; exceptions of `on_curve` propagate. Returns the number of curves seen
/// (read or failed).
std::size_t read_all_curves(CurveReader& reader, const std::string& file,
                            const std::function<void(std::size_t, ForceCurve&)>& on_curve,
                            std::vector<FileError>& errors);

/// Reads every curve of every file, calling `on_curve(file, index, curve)`. A file that
/// fails to open or read, or a curve whose `on_curve` throws an afm::Error, is recorded in
/// `errors` and the loop goes on.
void for_each_curve(const std::vector<std::string>& files, const ReadOptions& options,
                    const std::function<void(const std::string&, std::size_t, ForceCurve&)>& on_curve,
                    std::vector<FileError>& errors);

}  // namespace afm::io
