#include "test_support.hpp"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>
#include <sys/wait.h>

namespace afm::test {

std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("AFM_SHARED_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return std::filesystem::path(AFM_SHARED_DIR);
}

std::filesystem::path real_file(const std::string& relative) {
  return shared_dir() / "data" / "real" / relative;
}

std::filesystem::path source_dir() { return std::filesystem::path(AFM_SOURCE_DIR); }

std::filesystem::path find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string p = path != nullptr ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= p.size()) {
    auto end = p.find(':', start);
    if (end == std::string::npos) end = p.size();
    auto cand = std::filesystem::path(p.substr(start, end - start)) / name;
    std::error_code ec;
    if (std::filesystem::is_regular_file(cand, ec)) return cand;
    start = end + 1;
  }
  return {};
}

std::filesystem::path temp_dir(const std::string& name) {
  std::random_device rd;
  auto dir = std::filesystem::temp_directory_path() /
             ("afm-test-" + name + "-" + std::to_string(rd()));
  std::filesystem::create_directories(dir);
  return dir;
}

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

CommandResult run_afm(const std::string& args) {
  const char* bin = std::getenv("AFM_BIN");
  std::string exe = bin != nullptr ? bin : std::string(AFM_BINARY_DIR) + "/bin/afm";
  auto dir = temp_dir("run");
  auto out = dir / "out.txt";
  auto err = dir / "err.txt";
  std::string cmd = "'" + exe + "' " + args + " >'" + out.string() + "' 2>'" + err.string() +
                    "' </dev/null";
  int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove_all(dir);
  return r;
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot write " + path.string());
  f << text;
}

}  // namespace afm::test
