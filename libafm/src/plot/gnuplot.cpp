// Figures through gnuplot: a script with inline data blocks, run as `gnuplot script.gp`.
#include <algorithm>
#include <cmath>
#include <cstdlib>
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

std::string terminal_only(const std::filesystem::path& out, const RenderOptions& o) {
  auto ext = out.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".svg") {
    return fmt::format("set terminal svg size {},{} noenhanced font \"Helvetica,13\" background rgb \"white\"\n",
                       o.width_px, o.height_px);
  }
  if (ext == ".png") {
    return fmt::format("set terminal pngcairo size {},{} noenhanced font \"Helvetica,11\" background rgb \"white\"\n",
                       o.width_px, o.height_px);
  }
  // Vector output for papers: the same layout at 96 px per inch (cairo terminals).
  const double w_in = o.width_px / 96.0, h_in = o.height_px / 96.0;
  if (ext == ".pdf") {
    return fmt::format("set terminal pdfcairo size {:.4g}in,{:.4g}in noenhanced font \"Helvetica,10\" "
                       "background rgb \"white\"\n", w_in, h_in);
  }
  if (ext == ".eps") {
    return fmt::format("set terminal epscairo size {:.4g}in,{:.4g}in noenhanced font \"Helvetica,10\" "
                       "background rgb \"white\"\n", w_in, h_in);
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

// The body of one figure (after terminal/output): settings, data blocks, plot command.
std::string figure_body(const Figure& f, const std::string& prefix) {
  check(f);
  std::ostringstream s;
  s << "set title " << quote(f.title) << "\n";
  s << "set xlabel " << quote(f.x_label) << "\nset ylabel " << quote(f.y_label) << "\n";
  s << "set grid lc rgb \"#e0e0e0\"\nset border lw 1.2\nset tics out nomirror\n";
  if (f.key == "off") s << "unset key\n";
  else s << "set key " << f.key << " box opaque samplen 2\n";
  // A key below the plot needs room under the x label (else the opaque box covers it).
  if (f.key.rfind("below", 0) == 0) {
    // Up to one key row per entry (narrow panels stack them): x label + tics + rows.
    std::size_t entries = f.markers.size();
    for (const auto& ser : f.series) entries += ser.label.empty() ? 0 : 1;
    s << "set bmargin " << 4 + std::max<std::size_t>(entries, 2) << "\n";
  }
  else s << "unset bmargin\n";
  if (f.x_range) s << "set xrange [" << num(f.x_range->first) << ":" << num(f.x_range->second) << "]\n";
  else s << "set xrange [*:*]\n";
  if (f.y_range) s << "set yrange [" << num(f.y_range->first) << ":" << num(f.y_range->second) << "]\n";
  else s << "set yrange [*:*]\n";
  if (f.log_x) s << "set logscale x\n";
  if (f.log_y) s << "set logscale y\n";
  if (!f.x_categories.empty()) {
    s << "set xtics (";
    for (std::size_t i = 0; i < f.x_categories.size(); ++i)
      s << (i ? ", " : "") << quote(f.x_categories[i]) << " " << i;
    s << ") rotate by -30\n";
    if (!f.x_range)
      s << "set xrange [-0.6:" << num(static_cast<double>(f.x_categories.size()) - 0.4) << "]\n";
  }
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
    std::string with;
    switch (ser.style) {
      case Style::line: with = fmt::format("with lines lw {}", ser.width); break;
      case Style::points: with = "with points pt 7 ps 0.6"; break;
      case Style::linespoints: with = fmt::format("with linespoints lw {} pt 7 ps 0.7", ser.width); break;
      case Style::errorbars: with = "using 1:2:3 with yerrorbars pt 7 ps 0.9 lw 1.2"; break;
      case Style::steps: with = fmt::format("with steps lw {}", ser.width); break;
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
        with = ser.y_err.empty()
                   ? fmt::format("using 1:2:({}) with boxes fs solid 0.55 border lc rgb \"#333333\"", num(w))
                   : fmt::format("using 1:2:3:({}) with boxerrorbars fs solid 0.55", num(w));
        break;
      }
    }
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
                                6 + 2 * static_cast<int>(i % 4), quote(color), quote(m.label)));
  }
  s << "plot ";
  for (std::size_t i = 0; i < plots.size(); ++i) s << (i ? ", \\\n     " : "") << plots[i];
  s << "\n";
  return s.str();
}

std::string reset_panel() {
  return "unset object\nunset arrow\nunset label\nunset logscale\nset xtics autofreq norotate\n";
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
  return terminal(out, o) + "set output " + quote(out.string()) + "\n" + figure_body(fig, "f") +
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
  s << "set title " << quote(m.title) << "\nset xlabel " << quote(m.x_label) << "\nset ylabel "
    << quote(m.y_label) << "\nset cblabel " << quote(m.colorbar_label) << "\n";
  // NaN cells stay blank; no "set datafile missing", which would drop the points and
  // break the grid that "with image" needs.
  s << "set size ratio -1\nset tics out\nunset key\nset rmargin 14\n";  // room for the colour bar label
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
  s << "EOD\nplot $map using 1:2:3 with image\nunset output\n";
  return s.str();
}

std::string script(const Multiplot& mp, const std::filesystem::path& out, const RenderOptions& o) {
  if (mp.panels.empty()) throw InvalidArgument("multiplot '" + mp.title + "': no panels");
  if (mp.rows * mp.cols < mp.panels.size())
    throw InvalidArgument("multiplot '" + mp.title + "': more panels than rows x cols");
  std::ostringstream s;
  s << terminal(out, o) << "set output " << quote(out.string()) << "\n";
  s << "set multiplot layout " << mp.rows << "," << mp.cols << " title " << quote(mp.title) << "\n";
  for (std::size_t i = 0; i < mp.panels.size(); ++i) {
    s << reset_panel() << figure_body(mp.panels[i], fmt::format("p{}", i));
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
