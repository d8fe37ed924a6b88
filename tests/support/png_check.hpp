// Test helper: decodes an 8-bit non-interlaced PNG (what gnuplot's pngcairo writes) so
// tests can check its size and that the plot area holds drawn content.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace afm::test {

struct Image {
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> rgba;  ///< width * height * 4
  std::uint32_t pixel(std::uint32_t x, std::uint32_t y) const;  ///< 0xRRGGBB
};

/// Throws std::runtime_error when the file is not a valid PNG of the supported kinds.
Image read_png(const std::filesystem::path& path);

/// Fraction of pixels inside the central box (fractions of width/height) that differ
/// from the background colour (the corner pixel).
double ink_fraction(const Image& img, double x0 = 0.15, double y0 = 0.15, double x1 = 0.85,
                    double y1 = 0.85);

}  // namespace afm::test
