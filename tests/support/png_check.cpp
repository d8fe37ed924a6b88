#include "png_check.hpp"

#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <zlib.h>

namespace afm::test {

namespace {
std::uint32_t be32(const unsigned char* p) {
  return (std::uint32_t(p[0]) << 24) | (std::uint32_t(p[1]) << 16) | (std::uint32_t(p[2]) << 8) | p[3];
}
int paeth(int a, int b, int c) {
  int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}
}  // namespace

std::uint32_t Image::pixel(std::uint32_t x, std::uint32_t y) const {
  const auto* p = &rgba[(static_cast<std::size_t>(y) * width + x) * 4];
  return (std::uint32_t(p[0]) << 16) | (std::uint32_t(p[1]) << 8) | p[2];
}

Image read_png(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::string d((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto* b = reinterpret_cast<const unsigned char*>(d.data());
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (d.size() < 33 || std::equal(sig, sig + 8, b) == false) throw std::runtime_error("not a PNG: " + path.string());
  Image img;
  int depth = 0, ctype = 0, interlace = 0;
  std::string idat;
  std::vector<unsigned char> palette;
  std::size_t pos = 8;
  bool iend = false;
  while (pos + 12 <= d.size()) {
    const std::uint32_t len = be32(b + pos);
    const std::string type(d.data() + pos + 4, 4);
    if (pos + 12 + len > d.size()) throw std::runtime_error("PNG chunk truncated");
    const unsigned char* data = b + pos + 8;
    if (crc32(crc32(0, b + pos + 4, 4), data, len) != be32(data + len)) throw std::runtime_error("PNG CRC error");
    if (type == "IHDR") {
      img.width = be32(data);
      img.height = be32(data + 4);
      depth = data[8];
      ctype = data[9];
      interlace = data[12];
    } else if (type == "PLTE") {
      palette.assign(data, data + len);
    } else if (type == "IDAT") {
      idat.append(reinterpret_cast<const char*>(data), len);
    } else if (type == "IEND") {
      iend = true;
      break;
    }
    pos += 12 + len;
  }
  if (!iend) throw std::runtime_error("PNG without IEND");
  if (depth != 8 || interlace != 0) throw std::runtime_error("unsupported PNG depth/interlace");
  const int channels = ctype == 6 ? 4 : ctype == 2 ? 3 : ctype == 3 ? 1 : ctype == 0 ? 1 : ctype == 4 ? 2 : 0;
  if (channels == 0) throw std::runtime_error("unsupported PNG colour type");
  const std::size_t stride = static_cast<std::size_t>(img.width) * channels;
  std::vector<unsigned char> raw((stride + 1) * img.height);
  uLongf out_len = static_cast<uLongf>(raw.size());
  if (uncompress(raw.data(), &out_len, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) != Z_OK ||
      out_len != raw.size())
    throw std::runtime_error("PNG image data corrupt");
  std::vector<unsigned char> prev(stride, 0), cur(stride);
  img.rgba.resize(static_cast<std::size_t>(img.width) * img.height * 4);
  for (std::uint32_t y = 0; y < img.height; ++y) {
    const unsigned char* row = &raw[y * (stride + 1)];
    const int filter = row[0];
    for (std::size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<std::size_t>(channels) ? cur[i - channels] : 0;
      const int up = prev[i];
      const int c = i >= static_cast<std::size_t>(channels) ? prev[i - channels] : 0;
      int v = row[1 + i];
      switch (filter) {
        case 0: break;
        case 1: v += a; break;
        case 2: v += up; break;
        case 3: v += (a + up) / 2; break;
        case 4: v += paeth(a, up, c); break;
        default: throw std::runtime_error("bad PNG filter");
      }
      cur[i] = static_cast<unsigned char>(v);
    }
    for (std::uint32_t x = 0; x < img.width; ++x) {
      unsigned char* px = &img.rgba[(static_cast<std::size_t>(y) * img.width + x) * 4];
      const unsigned char* s = &cur[x * channels];
      if (ctype == 6 || ctype == 2) {
        px[0] = s[0]; px[1] = s[1]; px[2] = s[2]; px[3] = ctype == 6 ? s[3] : 255;
      } else if (ctype == 3) {
        const std::size_t k = s[0] * 3u;
        if (k + 2 >= palette.size()) throw std::runtime_error("PNG palette index");
        px[0] = palette[k]; px[1] = palette[k + 1]; px[2] = palette[k + 2]; px[3] = 255;
      } else {
        px[0] = px[1] = px[2] = s[0]; px[3] = ctype == 4 ? s[1] : 255;
      }
    }
    std::swap(prev, cur);
  }
  return img;
}

double ink_fraction(const Image& img, double x0, double y0, double x1, double y1) {
  const std::uint32_t bg = img.pixel(0, 0);
  std::size_t n = 0, ink = 0;
  for (auto y = static_cast<std::uint32_t>(y0 * img.height); y < static_cast<std::uint32_t>(y1 * img.height); ++y) {
    for (auto x = static_cast<std::uint32_t>(x0 * img.width); x < static_cast<std::uint32_t>(x1 * img.width); ++x) {
      ++n;
      if (img.pixel(x, y) != bg) ++ink;
    }
  }
  return n == 0 ? 0.0 : static_cast<double>(ink) / static_cast<double>(n);
}

}  // namespace afm::test
