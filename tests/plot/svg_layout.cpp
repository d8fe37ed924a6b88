#include "svg_layout.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <tuple>
#include <stdexcept>

#include <fmt/format.h>

namespace afm::test {

namespace {

// DejaVu Sans advance widths (em fractions) for printable ASCII, 0x20..0x7e.
constexpr double kAscii[95] = {
    0.318, 0.401, 0.460, 0.838, 0.636, 0.950, 0.780, 0.275, 0.390, 0.390, 0.500, 0.838, 0.318, 0.361, 0.318, 0.337,
    0.636, 0.636, 0.636, 0.636, 0.636, 0.636, 0.636, 0.636, 0.636, 0.636, 0.337, 0.337, 0.838, 0.838, 0.838, 0.531,
    1.000, 0.684, 0.686, 0.698, 0.770, 0.632, 0.575, 0.775, 0.752, 0.295, 0.295, 0.656, 0.557, 0.863, 0.748, 0.787,
    0.603, 0.787, 0.695, 0.635, 0.611, 0.732, 0.684, 0.989, 0.685, 0.611, 0.685, 0.390, 0.337, 0.390, 0.838, 0.500,
    0.500, 0.613, 0.635, 0.550, 0.635, 0.615, 0.352, 0.635, 0.634, 0.278, 0.278, 0.579, 0.278, 0.974, 0.634, 0.612,
    0.635, 0.635, 0.411, 0.521, 0.392, 0.634, 0.592, 0.818, 0.592, 0.592, 0.525, 0.636, 0.337, 0.636, 0.838};

std::string unescape(std::string s) {
  const std::pair<const char*, const char*> entities[] = {
      {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}, {"&#39;", "'"}, {"&amp;", "&"}};
  for (const auto& [from, to] : entities) {
    for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + 1)) s.replace(p, std::strlen(from), to);
  }
  return s;
}

std::string strip_tags(const std::string& s) {
  std::string out;
  bool in_tag = false;
  for (char c : s) {
    if (c == '<') in_tag = true;
    else if (c == '>') in_tag = false;
    else if (!in_tag) out += c;
  }
  return out;
}

// The value of attribute `name` in the tag text (quoted with ' or ").
std::string attribute(const std::string& tag, const std::string& name) {
  std::size_t p = 0;
  while ((p = tag.find(name, p)) != std::string::npos) {
    const bool word_start = p == 0 || tag[p - 1] == ' ' || tag[p - 1] == '\t' || tag[p - 1] == '\n';
    std::size_t q = p + name.size();
    while (q < tag.size() && tag[q] == ' ') ++q;
    if (word_start && q < tag.size() && tag[q] == '=') {
      ++q;
      while (q < tag.size() && tag[q] == ' ') ++q;
      if (q < tag.size() && (tag[q] == '"' || tag[q] == '\'')) {
        const char quote = tag[q];
        const std::size_t end = tag.find(quote, q + 1);
        if (end != std::string::npos) return tag.substr(q + 1, end - q - 1);
      }
    }
    p += name.size();
  }
  return {};
}

double number_after(const std::string& s, const std::string& key, std::size_t& pos) {
  const std::size_t p = s.find(key);
  if (p == std::string::npos) throw std::runtime_error("svg: no " + key + " in '" + s + "'");
  char* end = nullptr;
  const double v = std::strtod(s.c_str() + p + key.size(), &end);
  pos = static_cast<std::size_t>(end - s.c_str());
  return v;
}

// Every number pair of a path's d attribute (absolute M/L/C coordinates as gnuplot writes them).
void path_numbers(const std::string& d, std::vector<std::pair<double, double>>& out) {
  std::vector<double> v;
  const char* p = d.c_str();
  char cmd = 'M';
  while (*p != '\0') {
    if (std::isalpha(static_cast<unsigned char>(*p))) {
      if (v.size() % 2 == 0 && cmd != 'h' && cmd != 'v' && cmd != 'Z') {
        for (std::size_t i = 0; i + 1 < v.size(); i += 2) out.emplace_back(v[i], v[i + 1]);
      }
      v.clear();
      cmd = *p++;
      // Relative commands (gnuplot uses them only in its point glyph definitions) are skipped.
      if (std::islower(static_cast<unsigned char>(cmd))) cmd = 'h';
      continue;
    }
    if (*p == ',' || *p == ' ' || *p == '\t' || *p == '\n') {
      ++p;
      continue;
    }
    char* end = nullptr;
    const double x = std::strtod(p, &end);
    if (end == p) {
      ++p;
      continue;
    }
    v.push_back(x);
    p = end;
  }
  if (v.size() % 2 == 0 && cmd != 'h' && cmd != 'v')
    for (std::size_t i = 0; i + 1 < v.size(); i += 2) out.emplace_back(v[i], v[i + 1]);
}

struct Rect {
  double x0, y0, x1, y1;
};

// The text's rectangle in its own (unrotated) frame, around the anchor at the origin:
// ascent 0.76, descent 0.24 of the font size (DejaVu Sans).
Rect local_rect(const SvgText& t) {
  const double x0 = t.anchor == "middle" ? -0.5 * t.width : t.anchor == "end" ? -t.width : 0.0;
  return {x0, -0.76 * t.size, x0 + t.width, 0.24 * t.size};
}

std::pair<double, double> rotate(double x, double y, double deg) {
  const double a = deg * M_PI / 180.0;
  return {x * std::cos(a) - y * std::sin(a), x * std::sin(a) + y * std::cos(a)};
}

// Axis-aligned box on the canvas.
Rect canvas_box(const SvgText& t) {
  const Rect r = local_rect(t);
  Rect b{INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (double x : {r.x0, r.x1})
    for (double y : {r.y0, r.y1}) {
      const auto [u, v] = rotate(x, y, t.angle);
      b.x0 = std::min(b.x0, t.x + u);
      b.x1 = std::max(b.x1, t.x + u);
      b.y0 = std::min(b.y0, t.y + v);
      b.y1 = std::max(b.y1, t.y + v);
    }
  return b;
}

// Both texts in the frame of the first one's rotation (exact for texts of equal angle).
std::pair<Rect, Rect> same_frame(const SvgText& a, const SvgText& b) {
  auto placed = [&](const SvgText& t) {
    const auto [px, py] = rotate(t.x, t.y, -a.angle);
    const Rect r = local_rect(t);
    return Rect{px + r.x0, py + r.y0, px + r.x1, py + r.y1};
  };
  return {placed(a), placed(b)};
}

std::string shown(const std::string& s) { return s.size() > 40 ? s.substr(0, 37) + "..." : s; }

}  // namespace

double estimated_width(const std::string& text, double size) {
  double w = 0.0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c & 0xC0) == 0x80) continue;
    if (c >= 0x20 && c < 0x7f) w += kAscii[c - 0x20];
    else if (c >= 0x80) w += 0.70;  // ±, µ, superscripts, accented letters: at most this
  }
  return w * size;
}

SvgLayout parse_svg(const std::string& svg) {
  SvgLayout out;
  const std::size_t s = svg.find("<svg");
  if (s == std::string::npos) throw std::runtime_error("svg: no <svg> element");
  const std::string head = svg.substr(s, svg.find('>', s) - s);
  out.width = std::atof(attribute(head, "width").c_str());
  out.height = std::atof(attribute(head, "height").c_str());
  if (!(out.width > 0 && out.height > 0)) throw std::runtime_error("svg: no canvas size in '" + head + "'");
  const std::size_t end_svg = svg.find("</svg>", s);
  for (std::size_t p = svg.find("<text", s); p != std::string::npos && p < end_svg; p = svg.find("<text", p + 1)) {
    const std::size_t close = svg.find("</text>", p);
    const std::size_t open_end = svg.find('>', p);
    if (close == std::string::npos || open_end == std::string::npos) break;
    SvgText t;
    t.text = unescape(strip_tags(svg.substr(open_end + 1, close - open_end - 1)));
    // gnuplot puts position, rotation, font size and anchor on the enclosing <g>.
    const std::size_t g = svg.rfind("<g transform", p);
    if (g == std::string::npos || g < s) throw std::runtime_error("svg: text '" + t.text + "' without its <g>");
    const std::string gtag = svg.substr(g, svg.find('>', g) - g);
    const std::string tr = attribute(gtag, "transform");
    std::size_t q = 0;
    t.x = number_after(tr, "translate(", q);
    while (q < tr.size() && (tr[q] == ',' || tr[q] == ' ')) ++q;
    t.y = std::strtod(tr.c_str() + q, nullptr);
    if (tr.find("rotate(") != std::string::npos) t.angle = number_after(tr, "rotate(", q);
    const std::string fs = attribute(gtag, "font-size");
    t.size = fs.empty() ? 12.0 : std::atof(fs.c_str());
    t.anchor = attribute(gtag, "text-anchor");
    if (t.anchor.empty()) t.anchor = "start";
    while (!t.text.empty() && t.text.front() == ' ') t.text.erase(t.text.begin());
    while (!t.text.empty() && t.text.back() == ' ') t.text.pop_back();
    t.width = estimated_width(t.text, t.size);
    if (!t.text.empty()) out.texts.push_back(std::move(t));
  }
  // Paths of the canvas (not the point glyph definitions in <defs>).
  const std::size_t defs_end = svg.find("</defs>", s);
  for (std::size_t p = svg.find("<path", defs_end == std::string::npos ? s : defs_end);
       p != std::string::npos && p < end_svg; p = svg.find("<path", p + 1)) {
    const std::string tag = svg.substr(p, svg.find('>', p) - p);
    path_numbers(attribute(tag, "d"), out.path_points);
  }
  return out;
}

std::vector<std::string> layout_problems(const SvgLayout& L) {
  std::vector<std::string> out;
  constexpr double kTol = 1.0;  // px: rounding of gnuplot's positions
  for (const auto& t : L.texts) {
    const Rect b = canvas_box(t);
    const double left = -b.x0, right = b.x1 - L.width, top = -b.y0, bottom = b.y1 - L.height;
    const double worst = std::max({left, right, top, bottom});
    if (worst > kTol) {
      const char* side = worst == left ? "left" : worst == right ? "right" : worst == top ? "top" : "bottom";
      out.push_back(fmt::format("text '{}' leaves the {:.0f} x {:.0f} canvas by {:.0f} px on the {}", shown(t.text),
                                L.width, L.height, worst, side));
    }
  }
  for (std::size_t i = 0; i < L.texts.size(); ++i) {
    for (std::size_t j = i + 1; j < L.texts.size(); ++j) {
      const SvgText &a = L.texts[i], &b = L.texts[j];
      Rect ra, rb;
      if (std::abs(a.angle - b.angle) < 1e-6) {
        std::tie(ra, rb) = same_frame(a, b);
      } else {
        ra = canvas_box(a);
        rb = canvas_box(b);
      }
      const double ox = std::min(ra.x1, rb.x1) - std::max(ra.x0, rb.x0);
      const double oy = std::min(ra.y1, rb.y1) - std::max(ra.y0, rb.y0);
      if (ox > kTol && oy > kTol)
        out.push_back(fmt::format("texts '{}' and '{}' overlap ({:.0f} x {:.0f} px)", shown(a.text), shown(b.text),
                                  ox, oy));
    }
  }
  for (const auto& [x, y] : L.path_points) {
    if (x < -kTol || y < -kTol || x > L.width + kTol || y > L.height + kTol) {
      out.push_back(fmt::format("a path leaves the {:.0f} x {:.0f} canvas at ({:.0f}, {:.0f})", L.width, L.height, x, y));
      break;
    }
  }
  return out;
}

}  // namespace afm::test
