// Figures through gnuplot: a script with inline data blocks, run as `gnuplot script.gp`.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include <unistd.h>

#include <fmt/format.h>

#include "afm/error.hpp"
#include "afm/plot.hpp"
#include "afm/utf8.hpp"
#include "core/process.hpp"

namespace afm::plot {

namespace {

// A qualitative palette that stays readable in print and for colour-blind readers
// (Okabe & Ito 2008).
constexpr const char* kPalette[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                    "#E69F00", "#56B4E9", "#000000", "#F0E442"};

// A gnuplot string literal. The script says `set encoding utf8`, so text that is not valid
// UTF-8 (a Latin-1 file name in a title) is shown with U+FFFD, never passed on raw.
std::string quote(const std::string& text) {
  const std::string s = to_valid_utf8(text);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string num(double v) {
  if (!std::isfinite(v)) return "NaN";
  return fmt::format("{:.10g}", v);
}

std::string lower_extension(const std::filesystem::path& out) {
  auto ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// The terminal's default font size (svg: px; png: cairo points at 72 dpi, i.e. px; pdf/eps:
// points on a page of 96 px per inch) and its height in figure pixels.
struct TerminalFont {
  double size = 13.0;
  double px = 13.0;
};

TerminalFont terminal_font(const std::filesystem::path& out, const RenderOptions& o) {
  const std::string ext = lower_extension(out);
  const double k = std::clamp(o.font_scale, 0.5, 4.0);
  if (ext == ".svg") return {13.0 * k, 13.0 * k};
  if (ext == ".png") return {11.0 * k, 11.0 * k};
  return {10.0 * k, 10.0 * k * 96.0 / 72.0};
}

std::string terminal_only(const std::filesystem::path& out, const RenderOptions& o) {
  const std::string ext = lower_extension(out);
  const std::string font = fmt::format("font \"Helvetica,{:.3g}\"", terminal_font(out, o).size);
  if (ext == ".svg") {
    return fmt::format("set terminal svg size {},{} noenhanced {} background rgb \"white\"\n", o.width_px,
                       o.height_px, font);
  }
  if (ext == ".png") {
    return fmt::format("set terminal pngcairo size {},{} noenhanced {} background rgb \"white\"\n", o.width_px,
                       o.height_px, font);
  }
  // Vector output for papers: the same layout at 96 px per inch (cairo terminals).
  const double w_in = o.width_px / 96.0, h_in = o.height_px / 96.0;
  if (ext == ".pdf") {
    return fmt::format("set terminal pdfcairo size {:.4g}in,{:.4g}in noenhanced {} background rgb \"white\"\n",
                       w_in, h_in, font);
  }
  if (ext == ".eps") {
    return fmt::format("set terminal epscairo size {:.4g}in,{:.4g}in noenhanced {} background rgb \"white\"\n",
                       w_in, h_in, font);
  }
  throw InvalidArgument("plot output '" + out.string() + "': expected a .svg, .png, .pdf or .eps file name");
}

// Labels are UTF-8 (µm, 10⁻²⁰ J): gnuplot is told so before the terminal is set.
std::string terminal(const std::filesystem::path& out, const RenderOptions& o) {
  return "set encoding utf8\n" + terminal_only(out, o);
}

void check(const Figure& f) {
  if (f.series.empty() && f.markers.empty())
    throw InvalidArgument("figure '" + f.title + "': nothing to draw (no series)");
  if (f.x_label.empty() || f.y_label.empty())
    throw InvalidArgument("figure '" + f.title + "': every axis needs a label with its unit");
  for (const auto& s : f.series) {
    if (s.x.size() != s.y.size())
      throw InvalidArgument("figure '" + f.title + "', series '" + s.label + "': x and y differ in length");
    if (!s.y_err.empty() && s.y_err.size() != s.y.size())
      throw InvalidArgument("figure '" + f.title + "', series '" + s.label + "': y_err length differs");
  }
}


// ---------------------------------------------------------------------------------------
// Layout: gnuplot places margins itself but neither thins ticks that run together nor
// wraps a title wider than its panel; the size of one panel and the font decide both.

struct Layout {
  double width = 900, height = 600;  ///< the panel, px
  double font = 13;                  ///< font height, px
  double font_size = 13;             ///< the same in the terminal's unit (px or pt)
};

int glyph_pt(Shape s) {
  switch (s) {
    case Shape::circle: return 6;
    case Shape::triangle: return 8;
    case Shape::inverted_triangle: return 10;
    case Shape::diamond: return 12;
    case Shape::square: return 4;
    case Shape::filled_circle: return 7;
    case Shape::filled_diamond: return 13;
  }
  return 6;
}

// Wraps at spaces so that no line is wider than `max_px` (a word longer than that keeps its line).
std::string wrap(const std::string& text, double max_px, double font) {
  if (text_width_px(text, font) <= max_px) return text;
  std::string out, line, word;
  std::istringstream in(text);
  while (in >> word) {
    const std::string cand = line.empty() ? word : line + " " + word;
    if (!line.empty() && text_width_px(cand, font) > max_px) {
      out += (out.empty() ? "" : "\n") + line;
      line = word;
    } else {
      line = cand;
    }
  }
  out += (out.empty() ? "" : "\n") + line;
  return out;
}

std::size_t lines_of(const std::string& text) {
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// The extent of the drawn data on one axis (x or y), for the tick spacing.
std::optional<std::pair<double, double>> data_extent(const Figure& f, bool x) {
  double lo = INFINITY, hi = -INFINITY;
  auto take = [&](double v) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  };
  for (const auto& s : f.series) {
    const auto& v = x ? s.x : s.y;
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double e = !x && i < s.y_err.size() ? std::abs(s.y_err[i]) : 0.0;
      take(v[i] - e);
      take(v[i] + e);
    }
  }
  for (const auto& m : f.markers) take(x ? m.x : m.y);
  for (const auto& b : f.bands)
    if (b.vertical == x) {
      take(b.from);
      take(b.to);
    }
  for (const auto& l : f.lines)
    if (l.vertical == x) take(l.value);
  if (!(hi >= lo)) return std::nullopt;
  return std::pair{lo, hi};
}

std::string tick_label(double v) {
  if (std::abs(v) < 1e-300) v = 0.0;
  return fmt::format("{:g}", v);
}

// The smallest 1-2-5 tick step whose labels fit along `length_px` without running
// together: horizontally (x) each label's width plus two characters, vertically (y) two
// text heights per label. 0 when no step is needed (empty or degenerate range).
double tick_step(std::pair<double, double> range, bool x, double length_px, double font) {
  auto [lo, hi] = range;
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return 0.0;
  double step = std::pow(10.0, std::floor(std::log10(span / 10.0)));
  double fewest = 0.0;  // when no step fits: the one with the fewest ticks
  for (int guard = 0; guard < 40; ++guard) {
    for (double m : {1.0, 2.0, 5.0}) {
      const double st = m * step;
      if (span / st > 10.0) continue;
      // gnuplot extends an autoscaled axis to the next tick on each side.
      const double first = std::floor(lo / st) * st, last = std::ceil(hi / st) * st;
      const double n = std::round((last - first) / st) + 1.0;
      double need = 0.0;
      if (x) {
        double w = 0.0;
        for (double v = first; v <= last + 0.5 * st; v += st) w = std::max(w, text_width_px(tick_label(v), font));
        need = n * (w + 1.2 * font);
      } else {
        need = n * 1.9 * font;
      }
      if (need <= length_px) return st;
      if (fewest == 0.0 && n <= 2.0) fewest = st;
    }
    step *= 10.0;
  }
  return fewest;
}

// Plot-area size of a panel: the panel less the margins gnuplot will take (tick labels and
// the axis label on the left, title on top, tick labels and axis label below, a key below).
std::pair<double, double> plot_area(const Figure& f, const Layout& L, std::size_t title_lines, std::size_t key_rows) {
  const double w = L.width - 7.0 * L.font;
  const double h = L.height - (1.8 + 1.4 * static_cast<double>(title_lines)) * L.font - 4.5 * L.font -
                   1.5 * static_cast<double>(key_rows) * L.font - (f.x_categories.empty() ? 0.0 : 6.0 * L.font);
  return {std::max(w, 4.0 * L.font), std::max(h, 4.0 * L.font)};
}

// Tick settings: the step along each autoscaled linear axis (categorical x keeps its labels).
std::string tick_settings(const Figure& f, const Layout& L, std::pair<double, double> area) {
  std::ostringstream s;
  auto axis = [&](bool x) {
    if ((x && (f.log_x || !f.x_categories.empty())) || (!x && f.log_y)) return;
    auto r = x ? f.x_range : f.y_range;
    if (!r) r = data_extent(f, x);
    if (!r) return;
    const double st = tick_step(*r, x, x ? area.first : area.second, L.font);
    if (st > 0) s << "set " << (x ? "x" : "y") << "tics " << num(st) << "\n";
  };
  axis(true);
  axis(false);
  return s.str();
}

// The body of one figure (after terminal/output): settings, data blocks, plot command.
// The key's font scale (a key wider than its panel is set in a smaller font) and, for a
// key below the plot, its number of rows.
struct KeyLayout {
  std::size_t rows = 0;
  double scale = 1.0;
};

KeyLayout key_layout(const Figure& f, const Layout& L) {
  KeyLayout k;
  double widest = 0.0;
  std::size_t entries = f.markers.size();
  for (const auto& ser : f.series) entries += ser.label.empty() ? 0 : 1;
  for (const auto& ser : f.series) widest = std::max(widest, text_width_px(ser.label, L.font));
  for (const auto& m : f.markers) widest = std::max(widest, text_width_px(m.label, L.font));
  // The key is centred on the plot area, which the left margin shifts right: about the
  // panel less six characters is free. gnuplot sizes the box from a character count
  // (wider than the text) plus the sample and the padding.
  const double room = std::max(0.4 * L.width, L.width - 6.0 * L.font);
  const double key_width = 1.2 * widest + 5.0 * L.font;
  if (f.key != "off" && key_width > room) k.scale = std::max(0.6, room / key_width);
  if (f.key.rfind("below", 0) == 0) {
    // Entries side by side as long as they fit the panel, else stacked.
    const double per_row = std::max(1.0, std::floor(room / (k.scale * key_width)));
    k.rows = static_cast<std::size_t>(std::ceil(static_cast<double>(entries) / per_row));
  }
  return k;
}

// Category names as x tics, rotated to end at their tick, with the left margin the first
// one needs (empty without categories).
std::string category_ticks(const Figure& f, const Layout& L, const std::pair<double, double>& area) {
  if (f.x_categories.empty()) return {};
  std::ostringstream s;
  s << "set xtics (";
  for (std::size_t i = 0; i < f.x_categories.size(); ++i)
    s << (i ? ", " : "") << quote(f.x_categories[i]) << " " << i;
  // Rotated so that each label ends at its tick: the last one cannot run off the right edge;
  // the left margin holds the first one.
  s << ") rotate by 30 right\n";
  // The first tick sits 0.6 of a category into the plot (x range [-0.6, n - 0.4]); its
  // label reaches left by its width x cos 30 deg. gnuplot's margin unit is a character
  // width (about 0.6 of the font height).
  const double n = static_cast<double>(f.x_categories.size());
  const double reach = text_width_px(f.x_categories.front(), L.font) * std::cos(M_PI / 6.0) + L.font;
  const double tick = 0.6 / (n + 0.2) * area.first;
  const double margin = reach - tick;
  s << "set lmargin " << static_cast<int>(std::ceil(std::max(margin, 7.0 * L.font) / (0.6 * L.font))) << "\n";
  if (!f.x_range)
    s << "set xrange [-0.6:" << num(static_cast<double>(f.x_categories.size()) - 0.4) << "]\n";
  return s.str();
}

// Shaded bands and straight lines with their labels.
std::string bands_and_lines(const Figure& f) {
  std::ostringstream s;
  int obj = 1;
  int vertical_labels = 0;  // stacked, so that overlapping bands keep readable labels
  for (const auto& b : f.bands) {
    if (b.vertical)
      s << "set object " << obj << " rect from " << num(b.from) << ", graph 0 to " << num(b.to)
        << ", graph 1 fc rgb " << quote(b.color) << " fs solid 0.35 noborder behind\n";
    else
      s << "set object " << obj << " rect from graph 0, first " << num(b.from) << " to graph 1, first " << num(b.to)
        << " fc rgb " << quote(b.color) << " fs solid 0.35 noborder behind\n";
    if (!b.label.empty()) {
      if (b.vertical)
        s << "set label " << obj << " " << quote(b.label) << " at " << num(0.5 * (b.from + b.to)) << ", graph "
          << num(0.04 + 0.05 * vertical_labels++) << " center tc rgb \"#444444\"\n";
      else
        s << "set label " << obj << " " << quote(b.label) << " at graph 0.02, first " << num(0.5 * (b.from + b.to))
          << " left tc rgb \"#444444\"\n";
    }
    ++obj;
  }
  int arrow = 1;
  for (const auto& l : f.lines) {
    if (l.vertical)
      s << "set arrow " << arrow << " from " << num(l.value) << ", graph 0 to " << num(l.value)
        << ", graph 1 nohead lw 1.2 lc rgb " << quote(l.color) << (l.dashed ? " dt 2" : "") << "\n";
    else
      s << "set arrow " << arrow << " from graph 0, first " << num(l.value) << " to graph 1, first " << num(l.value)
        << " nohead lw 1.2 lc rgb " << quote(l.color) << (l.dashed ? " dt 2" : "") << "\n";
    if (!l.label.empty()) {
      if (l.vertical)
        s << "set label " << (100 + arrow) << " " << quote(l.label) << " at " << num(l.value)
          << ", graph 0.95 left offset 0.5,0 tc rgb " << quote(l.color) << "\n";
      else
        s << "set label " << (100 + arrow) << " " << quote(l.label) << " at graph 0.02, first " << num(l.value)
          << " left offset 0,0.6 tc rgb " << quote(l.color) << "\n";
    }
    ++arrow;
  }
  return s.str();
}

// The "with ..." part of a series' plot command.
std::string series_style(const Series& ser, const Figure& f) {
  switch (ser.style) {
    case Style::line: return fmt::format("with lines lw {}", ser.width);
    case Style::points: return fmt::format("with points pt {} ps {}", glyph_pt(ser.shape), num(ser.point_size));
    case Style::linespoints:
      return fmt::format("with linespoints lw {} pt {} ps 0.7", ser.width, glyph_pt(ser.shape));
    case Style::errorbars: return fmt::format("using 1:2:3 with yerrorbars pt {} ps 0.9 lw 1.2", glyph_pt(ser.shape));
    case Style::steps: return fmt::format("with steps lw {}", ser.width);
    case Style::boxes: {
      double w = 0.7;
      if (f.x_categories.empty() && ser.x.size() >= 2) {
        std::vector<double> xs = ser.x;
        std::sort(xs.begin(), xs.end());
        double dmin = INFINITY;
        for (std::size_t j = 1; j < xs.size(); ++j)
          if (xs[j] > xs[j - 1]) dmin = std::min(dmin, xs[j] - xs[j - 1]);
        if (std::isfinite(dmin)) w = 0.92 * dmin;
      }
      return ser.y_err.empty()
                 ? fmt::format("using 1:2:({}) with boxes fs solid 0.55 border lc rgb \"#333333\"", num(w))
                 : fmt::format("using 1:2:3:({}) with boxerrorbars fs solid 0.55", num(w));
    }
  }
  return {};
}

std::string figure_body(const Figure& f, const std::string& prefix, const Layout& L) {
  check(f);
  std::ostringstream s;
  // gnuplot centres a title over the plot area, which the left margin shifts right: the
  // room is the panel less about six characters.
  const std::string title = wrap(f.title, std::max(0.5 * L.width, L.width - 6.0 * L.font), L.font);
  const KeyLayout key = key_layout(f, L);
  const std::size_t key_rows = key.rows;
  const double key_scale = key.scale;
  const auto area = plot_area(f, L, lines_of(title), key_rows);
  s << "set title " << quote(title) << "\n";
  s << "set xlabel " << quote(wrap(f.x_label, area.first, L.font)) << "\nset ylabel "
    << quote(wrap(f.y_label, area.second, L.font)) << "\n";
  s << "set grid lc rgb \"#e0e0e0\"\nset border lw 1.2\nset tics out nomirror\n";
  s << tick_settings(f, L, area);
  if (f.pad > 0)
    s << "set offsets graph " << num(f.pad) << ", graph " << num(f.pad) << ", graph " << num(f.pad) << ", graph "
      << num(f.pad) << "\n";
  else
    s << "set offsets 0, 0, 0, 0\n";
  bool any_title = !f.markers.empty();
  for (const auto& ser : f.series) any_title = any_title || !ser.label.empty();
  if (f.key == "off" || !any_title) s << "unset key\n";  // never an empty key box
  else
    s << "set key " << f.key << " box opaque samplen 2 width 1"  // width: room for cairo's wider text
      << (key_scale < 1.0 ? fmt::format(" font \",{:.3g}\"", L.font_size * key_scale) : std::string(" font \"\""))
      << "\n";
  // A key below the plot needs room under the x label (else the opaque box covers it):
  // x tick labels + x label + the key's rows and its box.
  if (key_rows > 0)
    s << "set bmargin " << static_cast<int>(std::ceil(4.0 + key_scale * static_cast<double>(key_rows) + 1.0)) << "\n";
  else s << "unset bmargin\n";
  s << "unset lmargin\n";
  if (f.x_range) s << "set xrange [" << num(f.x_range->first) << ":" << num(f.x_range->second) << "]\n";
  else s << "set xrange [*:*]\n";
  if (f.y_range) s << "set yrange [" << num(f.y_range->first) << ":" << num(f.y_range->second) << "]\n";
  else s << "set yrange [*:*]\n";
  if (f.log_x) s << "set logscale x\n";
  if (f.log_y) s << "set logscale y\n";
  s << category_ticks(f, L, area);
  s << bands_and_lines(f);
  // Data blocks.
  std::vector<std::string> plots;
  std::size_t ci = 0;
  for (std::size_t i = 0; i < f.series.size(); ++i) {
    const Series& ser = f.series[i];
    const std::string name = fmt::format("${}s{}", prefix, i);
    s << name << " << EOD\n";
    for (std::size_t j = 0; j < ser.x.size(); ++j) {
      s << num(ser.x[j]) << " " << num(ser.y[j]);
      if (!ser.y_err.empty()) s << " " << num(ser.y_err[j]);
      s << "\n";
    }
    s << "EOD\n";
    const std::string color = ser.color.empty() ? kPalette[ci++ % 8] : ser.color;
    const std::string with = series_style(ser, f);
    std::string using_part = (ser.style == Style::errorbars || ser.style == Style::boxes) ? "" : "using 1:2 ";
    plots.push_back(fmt::format("{} {}{} lc rgb {}{} title {}", name, using_part, with, quote(color),
                                ser.dashed ? " dt 2" : "", quote(ser.label)));
  }
  for (std::size_t i = 0; i < f.markers.size(); ++i) {
    const Marker& m = f.markers[i];
    const std::string name = fmt::format("${}m{}", prefix, i);
    s << name << " << EOD\n" << num(m.x) << " " << num(m.y) << "\nEOD\n";
    const std::string color = m.color.empty() ? "#000000" : m.color;
    plots.push_back(fmt::format("{} using 1:2 with points pt {} ps 1.8 lw 2 lc rgb {} title {}", name,
                                glyph_pt(m.shape), quote(color), quote(m.label)));
  }
  s << "plot ";
  for (std::size_t i = 0; i < plots.size(); ++i) s << (i ? ", \\\n     " : "") << plots[i];
  s << "\n";
  return s.str();
}

std::string reset_panel() {
  return "unset object\nunset arrow\nunset label\nunset logscale\nset xtics autofreq norotate\nset ytics autofreq\n";
}

Layout layout_of(const std::filesystem::path& out, const RenderOptions& o, std::size_t rows = 1, std::size_t cols = 1,
                 bool title = false) {
  const double font = terminal_font(out, o).px;
  const double h = o.height_px - (title ? 2.0 * font : 0.0);
  return {static_cast<double>(o.width_px) / static_cast<double>(cols), h / static_cast<double>(rows), font,
          terminal_font(out, o).size};
}

void run(const std::string& text, const std::filesystem::path& out) {
  auto gp = find_gnuplot();
  if (!gp) {
    throw Error("plot: gnuplot not found (install it with 'apt-get install gnuplot-nox'; "
                "scripts/setup.sh does), or set AFM_GNUPLOT to its path");
  }
  std::random_device rd;
  const auto dir = std::filesystem::temp_directory_path();
  const auto script_path = dir / fmt::format("afm-plot-{}.gp", rd());
  const auto err_path = dir / fmt::format("afm-plot-{}.err", rd());
  {
    std::ofstream f(script_path);
    f << text;
    if (!f) throw Error("plot: cannot write " + script_path.string());
  }
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  std::filesystem::remove(out);
  int exit_status = 0;
  try {
    exit_status = run_process({gp->string(), script_path.string()}, "plot", err_path.string()).exit_status;
  } catch (const Error&) {
    std::filesystem::remove(script_path);
    std::filesystem::remove(err_path);
    throw;
  }
  std::string err;
  {
    std::ifstream e(err_path);
    err.assign(std::istreambuf_iterator<char>(e), std::istreambuf_iterator<char>());
  }
  std::filesystem::remove(script_path);
  std::filesystem::remove(err_path);
  if (exit_status != 0 || !std::filesystem::exists(out) || std::filesystem::file_size(out) == 0) {
    throw Error("plot: gnuplot failed writing " + out.string() + (err.empty() ? "" : ": " + err.substr(0, 600)));
  }
}

}  // namespace

double text_width_px(const std::string& text, double font_px) {
  // Advance widths as a fraction of the font size (DejaVu Sans, the usual substitute for
  // Helvetica, rounded up): narrow, medium, wide, capitals, digits; other letters 0.62.
  double w = 0.0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c & 0xC0) == 0x80) continue;  // UTF-8 continuation byte
    if (c >= 0x80) w += 0.66;
    else if (std::strchr("ijl.,:;'|! ", c) != nullptr) w += 0.32;
    else if (std::strchr("ft()[]-r/", c) != nullptr) w += 0.42;
    else if (std::strchr("mwMW", c) != nullptr) w += 0.98;
    else if (c >= 'A' && c <= 'Z') w += 0.74;
    else if (c >= '0' && c <= '9') w += 0.64;
    else w += 0.62;
  }
  return w * font_px;
}

std::optional<std::filesystem::path> find_gnuplot() {
  if (const char* env = std::getenv("AFM_GNUPLOT"); env != nullptr && *env != '\0') {
    if (access(env, X_OK) == 0) return std::filesystem::path(env);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  std::string p = path != nullptr ? path : "/usr/bin:/bin";
  std::size_t start = 0;
  while (start <= p.size()) {
    auto end = p.find(':', start);
    if (end == std::string::npos) end = p.size();
    auto cand = std::filesystem::path(p.substr(start, end - start)) / "gnuplot";
    if (access(cand.c_str(), X_OK) == 0) return cand;
    start = end + 1;
  }
  return std::nullopt;
}

std::string script(const Figure& fig, const std::filesystem::path& out, const RenderOptions& o) {
  return terminal(out, o) + "set output " + quote(out.string()) + "\n" + figure_body(fig, "f", layout_of(out, o)) +
         "unset output\n";
}

std::string script(const HeatMap& m, const std::filesystem::path& out, const RenderOptions& o) {
  if (m.nx == 0 || m.ny == 0 || m.values.size() != m.nx * m.ny)
    throw InvalidArgument("heat map '" + m.title + "': values do not fill the " +
                          std::to_string(m.nx) + " x " + std::to_string(m.ny) + " grid");
  if (m.x_label.empty() || m.y_label.empty() || m.colorbar_label.empty())
    throw InvalidArgument("heat map '" + m.title + "': axes and colour bar need labels with units");
  std::ostringstream s;
  s << terminal(out, o) << "set output " << quote(out.string()) << "\n";
  s << "set title " << quote(wrap(m.title, 0.9 * o.width_px, layout_of(out, o).font)) << "\nset xlabel "
    << quote(m.x_label) << "\nset ylabel "
    << quote(m.y_label) << "\nset cblabel " << quote(m.colorbar_label) << "\n";
  // NaN cells stay blank; no "set datafile missing", which would drop the points and
  // break the grid that "with image" needs.
  s << "set size ratio -1\nset tics out nomirror\nunset key\nset rmargin 14\n";  // room for the colour bar label
  // Perceptually uniform (viridis-like) palette.
  s << "set palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', 3 '#5ec962', 4 '#fde725')\n";
  s << "set xrange [" << num(m.x0 - 0.5 * m.dx) << ":" << num(m.x0 + (m.nx - 0.5) * m.dx) << "]\n";
  s << "set yrange [" << num(m.y0 - 0.5 * m.dy) << ":" << num(m.y0 + (m.ny - 0.5) * m.dy) << "]\n";
  s << "$map << EOD\n";
  for (std::size_t iy = 0; iy < m.ny; ++iy) {
    for (std::size_t ix = 0; ix < m.nx; ++ix) {
      s << num(m.x0 + ix * m.dx) << " " << num(m.y0 + iy * m.dy) << " " << num(m.values[iy * m.nx + ix])
        << "\n";
    }
    s << "\n";
  }
  // SVG: one rectangle per cell (`pixels`), drawn with crisp edges, so that a viewer does not
  // smooth a small map into a blur; raster and PDF output draw the image as it is.
  s << "EOD\nplot $map using 1:2:3 with image" << (lower_extension(out) == ".svg" ? " pixels" : "")
    << "\nunset output\n";
  return s.str();
}

std::string script(const Multiplot& mp, const std::filesystem::path& out, const RenderOptions& o) {
  if (mp.panels.empty()) throw InvalidArgument("multiplot '" + mp.title + "': no panels");
  if (mp.rows * mp.cols < mp.panels.size())
    throw InvalidArgument("multiplot '" + mp.title + "': more panels than rows x cols");
  std::ostringstream s;
  s << terminal(out, o) << "set output " << quote(out.string()) << "\n";
  const Layout L = layout_of(out, o, mp.rows, mp.cols, true);
  s << "set multiplot layout " << mp.rows << "," << mp.cols << " title "
    << quote(wrap(mp.title, 0.95 * o.width_px, L.font)) << "\n";
  for (std::size_t i = 0; i < mp.panels.size(); ++i) {
    s << reset_panel() << figure_body(mp.panels[i], fmt::format("p{}", i), L);
  }
  s << "unset multiplot\nunset output\n";
  return s.str();
}

void render(const Figure& fig, const std::filesystem::path& out, const RenderOptions& o) {
  run(script(fig, out, o), out);
}
void render(const HeatMap& m, const std::filesystem::path& out, const RenderOptions& o) {
  run(script(m, out, o), out);
}
void render(const Multiplot& mp, const std::filesystem::path& out, const RenderOptions& o) {
  run(script(mp, out, o), out);
}

}  // namespace afm::plot
