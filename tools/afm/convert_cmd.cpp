// afm convert FILE -o OUT.csv: writes the native afm-curve format. A file with several
// curves (a force map) gives OUT_0000.csv, OUT_0001.csv, ... unless --curve picks one.
#include <filesystem>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "cli_common.hpp"
#include "commands.hpp"

namespace afm::cli {

namespace {

struct ConvertOptions {
  InputOptions in;
  std::string output;
  std::optional<std::size_t> curve;
};

std::filesystem::path numbered(const std::filesystem::path& out, std::size_t i) {
  auto stem = out.stem().string();
  auto ext = out.extension().string();
  return out.parent_path() / fmt::format("{}_{:04d}{}", stem, i, ext.empty() ? ".csv" : ext);
}

int run_convert(const ConvertOptions& o) {
  if (o.in.files.size() != 1) throw InvalidArgument("convert takes exactly one input file");
  const io::ReadOptions ro = o.in.read_options();
  auto reader = io::open(o.in.files.front(), ro);
  std::vector<ForceCurve> selected;
  std::vector<FileError> errors;
  std::size_t index = 0, total = 0;
  std::vector<std::size_t> indices;
  while (true) {
    std::optional<ForceCurve> c;
    try {
      c = reader->next();
    } catch (const Error& e) {
      errors.push_back({o.in.files.front(), e.what()});
      if (!reader->can_continue()) break;
      ++index;
      continue;
    }
    if (!c) break;
    ++total;
    if (!o.curve || *o.curve == index) {
      selected.push_back(std::move(*c));
      indices.push_back(index);
    }
    ++index;
  }
  if (o.curve && selected.empty())
    throw InvalidArgument(fmt::format("--curve {}: the file has {} curves", *o.curve, total));
  std::size_t written = 0;
  for (std::size_t i = 0; i < selected.size(); ++i) {
    const auto path = selected.size() == 1 ? std::filesystem::path(o.output) : numbered(o.output, indices[i]);
    io::write_native(selected[i], path);
    fmt::print("{}\n", path.string());
    ++written;
  }
  report_errors(errors);
  return batch_exit_code(written, errors);
}

}  // namespace

void setup_convert(CLI::App& app) {
  auto opts = std::make_shared<ConvertOptions>();
  auto* sub = app.add_subcommand("convert", "Convert a curve file to the native afm-curve CSV format");
  add_input_options(sub, opts->in);
  sub->add_option("-o,--output", opts->output, "Output file (.csv)")->required();
  sub->add_option("--curve", opts->curve, "Write only this curve of a multi-curve file (0-based)");
  sub->footer(kExitCodesHelp);
  set_action(sub, [opts] { return run_convert(*opts); });
}

}  // namespace afm::cli
