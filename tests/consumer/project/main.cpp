// Reads a native curve given on the command line and prints its force at the last
// retract point, in nN, so the test can check a number computed through the library.
#include <cstdio>

#include <afm/io.hpp>

int main(int argc, char** argv) {
  if (argc != 2) return 1;
  auto curves = afm::io::read_all(argv[1]);
  const auto& c = curves.at(0);
  const auto f = c.force_N(c.segments.size() - 1);
  std::printf("force_nN=%.6f\n", f.back() * 1e9);
  return 0;
}
