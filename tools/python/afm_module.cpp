// The Python package `afm` (module afm._afm): curves read lazily from any format libafm
// reads, with numpy views of their channels; the pull-off analysis of a curve and of a
// campaign, with results whose to_dict() has the keys of `afm pulloff --json`; the typed
// bridge to Hamaker inputs. The GIL is released while files are parsed and curves analysed.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "afm/campaign.hpp"
#include "afm/error.hpp"
#include "afm/hamaker.hpp"
#include "afm/io.hpp"
#include "afm/stats.hpp"
#include "json_common.hpp"
#include "pulloff_json.hpp"

namespace py = pybind11;

namespace {

using afm::ForceCurve;
using afm::Segment;

// JSON made by the tools' one serializer, handed to Python as dicts and lists.
py::object to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// A numpy array that views `v` (no copy); `owner` keeps the memory alive.
py::array_t<double> view(const std::vector<double>& v, py::handle owner) {
  return py::array_t<double>({static_cast<py::ssize_t>(v.size())}, {static_cast<py::ssize_t>(sizeof(double))},
                             v.data(), owner);
}

// A numpy array that owns a new vector (derived channels: metres from volts, forces).
py::array_t<double> owned(std::vector<double> v) {
  auto* heap = new std::vector<double>(std::move(v));
  py::capsule free_when_done(heap, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  return py::array_t<double>({static_cast<py::ssize_t>(heap->size())}, {static_cast<py::ssize_t>(sizeof(double))},
                             heap->data(), free_when_done);
}

// A curve shared between its Python object and the segments that view its arrays.
struct Curve {
  std::shared_ptr<ForceCurve> c;
  std::string path;
  std::size_t index = 0;
};

struct SegmentView {
  std::shared_ptr<ForceCurve> c;
  std::size_t i = 0;
  const Segment& s() const { return c->segments[i]; }
};

// Lazy iteration over the curves of one file.
struct CurveIterator {
  std::unique_ptr<afm::io::CurveReader> reader;
  std::string path;
  std::size_t index = 0;
  Curve next() {
    std::optional<ForceCurve> c;
    {
      py::gil_scoped_release release;
      c = reader->next();
    }
    if (!c) throw py::stop_iteration();
    return Curve{std::make_shared<ForceCurve>(std::move(*c)), path, index++};
  }
};

afm::adhesion::CampaignOptions campaign_options(const std::vector<std::string>& group_by, const std::string& coverage,
                                                const std::string& contact_method, const std::string& baseline,
                                                std::optional<std::size_t> populations, unsigned threads) {
  afm::adhesion::CampaignOptions o;
  o.group_by = group_by;
  o.coverage = afm::stats::parse_coverage(coverage);
  o.pulloff.contact.method = afm::adhesion::parse_contact_method(contact_method);
  o.pulloff.baseline.region = afm::baseline::parse_region(baseline);
  if (populations) o.mixture.fixed_components = *populations;
  o.threads = threads;
  o.validate();
  return o;
}

struct CampaignResult {
  afm::adhesion::Campaign campaign;
  afm::adhesion::CampaignOptions options;
  std::string group_by_text, populations_text;
};

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

// The exception types live as long as the interpreter: they are never destroyed (a
// static py::object would be released after the interpreter has finalised).
struct Exceptions {
  py::exception<afm::Error>* error;
  py::exception<afm::ParseError>* parse;
  py::exception<afm::MissingMetadata>* missing;
  py::exception<afm::UnsupportedFormat>* unsupported;
};
Exceptions* exceptions = nullptr;

void register_errors(py::module_& m) {
  auto* error = new py::exception<afm::Error>(m, "Error");
  exceptions = new Exceptions{error, new py::exception<afm::ParseError>(m, "ParseError", error->ptr()),
                              new py::exception<afm::MissingMetadata>(m, "MissingMetadata", error->ptr()),
                              new py::exception<afm::UnsupportedFormat>(m, "UnsupportedFormat", error->ptr())};
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const afm::ParseError& e) {
      auto& parse_error = *exceptions->parse;
      py::object ex = py::handle(parse_error.ptr())(e.what());
      const auto& w = e.where();
      ex.attr("path") = e.file();
      ex.attr("line") = w.line ? py::cast(*w.line) : py::none();
      ex.attr("column") = w.column ? py::cast(*w.column) : py::none();
      ex.attr("byte_offset") = w.byte_offset ? py::cast(*w.byte_offset) : py::none();
      ex.attr("entry") = w.entry;
      PyErr_SetObject(parse_error.ptr(), ex.ptr());
    } catch (const afm::MissingMetadata& e) {
      auto& missing = *exceptions->missing;
      py::object ex = py::handle(missing.ptr())(e.what());
      ex.attr("quantity") = e.quantity();
      PyErr_SetObject(missing.ptr(), ex.ptr());
    } catch (const afm::InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const afm::UnsupportedFormat& e) {
      (*exceptions->unsupported)(e.what());
    } catch (const afm::Error& e) {
      (*exceptions->error)(e.what());
    }
  });
}

void register_curves(py::module_& m) {
  py::class_<SegmentView>(m, "Segment", "One segment of a curve (approach, retract, pause) with numpy views of its channels.")
      .def_property_readonly("kind", [](const SegmentView& v) { return std::string(afm::to_string(v.s().kind)); },
                             "approach, retract, pause or unknown")
      .def_property_readonly("label", [](const SegmentView& v) { return v.s().label; }, "the file's name for it")
      .def_property_readonly(
          "z_m", [](py::object self) { auto& v = self.cast<SegmentView&>(); return view(v.s().z_m, self); },
          "piezo z in metres, toward the sample positive (a view, no copy)")
      .def_property_readonly(
          "deflection_m",
          [](py::object self) {
            auto& v = self.cast<SegmentView&>();
            if (v.s().deflection_unit == afm::DeflectionUnit::metre) return view(v.s().deflection, self);
            return owned(v.c->deflection_m(v.i));
          },
          "deflection in metres, repulsion positive (a view when the file stores metres)")
      .def_property_readonly(
          "force_N", [](const SegmentView& v) { return owned(v.c->force_N(v.i)); },
          "force in newtons, F = k deflection (MissingMetadata without k)")
      .def_property_readonly(
          "time_s",
          [](py::object self) { auto& v = self.cast<SegmentView&>(); return view(v.s().time_s, self); },
          "time in seconds (empty when the file has none)")
      .def("__len__", [](const SegmentView& v) { return v.s().size(); })
      .def("__repr__", [](const SegmentView& v) {
        return "<afm.Segment " + std::string(afm::to_string(v.s().kind)) + ", " + std::to_string(v.s().size()) +
               " points>";
      });

  py::class_<Curve>(m, "Curve", "A force curve: segments and metadata (SI).")
      .def_property_readonly("segments",
                             [](const Curve& c) {
                               std::vector<SegmentView> out;
                               for (std::size_t i = 0; i < c.c->segments.size(); ++i) out.push_back({c.c, i});
                               return out;
                             })
      .def_property_readonly("metadata", [](const Curve& c) { return to_python(afm::cli::metadata_json(c.c->meta)); },
                             "metadata as a dict, SI values with unit-suffixed keys, as `afm inspect --json`")
      .def_property_readonly("warnings", [](const Curve& c) { return c.c->warnings; })
      .def_readonly("path", &Curve::path)
      .def_readonly("index", &Curve::index, "the curve's index in its file")
      .def("__repr__", [](const Curve& c) {
        return "<afm.Curve " + c.path + " #" + std::to_string(c.index) + ", " + std::to_string(c.c->segments.size()) +
               " segments>";
      });

  py::class_<CurveIterator>(m, "CurveIterator")
      .def("__iter__", [](CurveIterator& it) -> CurveIterator& { return it; })
      .def("__next__", &CurveIterator::next);

  m.def(
      "open",
      [](const std::string& path, const std::string& format) {
        afm::io::ReadOptions ro;
        ro.format = format;
        CurveIterator it;
        {
          py::gil_scoped_release release;
          it.reader = afm::io::open(path, ro);
        }
        it.path = path;
        return it;
      },
      py::arg("path"), py::arg("format") = "",
      "Opens a curve file of any format libafm reads (detected from its content, or `format`) and "
      "iterates its curves lazily: one curve is read per step, so a force map never sits whole in memory.");
}

void register_analysis(py::module_& m) {
  py::class_<afm::adhesion::CurveResult>(m, "PulloffResult", "The pull-off analysis of one curve.")
      .def_property_readonly("ok", [](const afm::adhesion::CurveResult& r) { return r.r.ok(); })
      .def_property_readonly("flags", [](const afm::adhesion::CurveResult& r) { return afm::adhesion::flag_names(r.r.flags); })
      .def_property_readonly("pulloff_deflection_m", [](const afm::adhesion::CurveResult& r) { return r.r.pulloff_deflection_m; })
      .def_property_readonly("pulloff_force_N", [](const afm::adhesion::CurveResult& r) { return r.r.pulloff_force_N; })
      .def_property_readonly("snap_in_force_N", [](const afm::adhesion::CurveResult& r) { return r.r.snap_in_force_N; })
      .def_property_readonly("adhesion_work_J", [](const afm::adhesion::CurveResult& r) { return r.r.adhesion_work_J; })
      .def_property_readonly("contact_z_m", [](const afm::adhesion::CurveResult& r) {
        return r.r.contact.found ? std::optional<double>(r.r.contact.z_m) : std::nullopt;
      })
      .def_readonly("group", &afm::adhesion::CurveResult::group)
      .def_readonly("population", &afm::adhesion::CurveResult::population)
      .def("to_dict", [](const afm::adhesion::CurveResult& r) { return to_python(afm::cli::curve_json(r)); },
           "the keys of one entry of curves[] in `afm pulloff --json`");

  py::class_<CampaignResult>(m, "Campaign", "A pull-off campaign: curves, groups, populations, errors.")
      .def_property_readonly("curves", [](const CampaignResult& c) { return c.campaign.curves; })
      .def_property_readonly("errors", [](const CampaignResult& c) {
        std::vector<std::pair<std::string, std::string>> out;
        for (const auto& e : c.campaign.errors) out.emplace_back(e.file, e.message);
        return out;
      }, "(file, message) of every file or curve that failed; the others were analysed")
      .def("to_dict", [](const CampaignResult& c) {
        return to_python(afm::cli::campaign_json(c.campaign, c.options, c.group_by_text, c.populations_text));
      }, "the same dict as `afm pulloff --json` on the same files and options");

  m.def(
      "pulloff",
      [](const Curve& c, const std::string& contact_method, const std::string& baseline) {
        const auto o = campaign_options({"sample"}, "t", contact_method, baseline, std::nullopt, 1);
        py::gil_scoped_release release;
        return afm::adhesion::analyze_curve(*c.c, c.path, c.index, o);
      },
      py::arg("curve"), py::arg("contact_method") = "rov", py::arg("baseline") = "auto",
      "Pull-off of one curve (baseline, contact point, snap-off, snap-in, adhesion work, flags).");

  m.def(
      "analyze_campaign",
      [](const std::vector<std::string>& paths, const std::vector<std::string>& group_by, const std::string& coverage,
         const std::string& contact_method, const std::string& baseline, std::optional<std::size_t> populations,
         unsigned threads) {
        CampaignResult out;
        out.options = campaign_options(group_by, coverage, contact_method, baseline, populations, threads);
        out.group_by_text = join(group_by);
        out.populations_text = populations ? std::to_string(*populations) : "auto";
        py::gil_scoped_release release;
        out.campaign = afm::adhesion::analyze_campaign(paths, out.options);
        return out;
      },
      py::arg("paths"), py::arg("group_by") = std::vector<std::string>{"sample"}, py::arg("coverage") = "t",
      py::arg("contact_method") = "rov", py::arg("baseline") = "auto", py::arg("populations") = py::none(),
      py::arg("threads") = 0,
      "Pull-off of every curve of `paths`, grouped (sample, probe, environment, file, spring_constant or a "
      "metadata key), with each group's mean and 95 % interval, populations and cantilevers. A bad file is "
      "listed in .errors and costs only itself.");
}

}  // namespace

PYBIND11_MODULE(_afm, m) {
  m.doc() = "libafm: AFM force spectroscopy (pull-off, contact mechanics, Hamaker constants)";
  register_errors(m);
  register_curves(m);
  register_analysis(m);
}
