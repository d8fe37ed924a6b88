#include "examples.hpp"

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace afm::cli {
namespace {

// Command path ("" for afm itself, "plot curve" for a subcommand) -> its examples, in the
// order a user would run them. Later lines may use the files earlier lines of the same
// command wrote (campaign.json, sim.csv).
const std::map<std::string, std::vector<std::string>>& table() {
  static const std::map<std::string, std::vector<std::string>> t = {
      {"", {"afm pulloff data/samples/silica-sample.csv", "afm reproduce thesis"}},
      {"inspect", {"afm inspect data/samples/silica-sample.csv",
                   "afm inspect data/samples/force-map-8x8/map_0_0.csv.gz --json"}},
      {"convert", {"afm convert data/thesis-campaign/mica_001.csv.gz -o mica_001.csv"}},
      {"pulloff", {"afm pulloff data/samples/silica-sample.csv",
                   "afm pulloff data/thesis-campaign/*.csv.gz --group-by sample --json > campaign.json"}},
      {"fit", {"afm fit data/samples/silica-sample.csv",
               "afm fit data/samples/silica-sample.csv --model dmt --json"}},
      {"hamaker", {"afm hamaker --deflection 104.54nm --deflection-u 1.40nm --spring-constant 0.485N/m --tip-radius 19.7nm",
                   "afm pulloff data/thesis-campaign/*.csv.gz --group-by sample --json > campaign.json",
                   "afm hamaker --from-pulloff campaign.json --assume-typical-u"}},
      {"tabor", {"afm tabor --hamaker 12.8e-20J --tip-radius 35nm --E1 70.7GPa --nu1 0.17 --E2 280GPa --nu2 0.27"}},
      {"asperity", {"afm asperity --radii 30nm,25nm", "afm asperity --scan data/examples/probe_scan.txt"}},
      {"tip-radius", {"afm tip-radius data/examples/grating_profile.txt"}},
      {"table", {"afm pulloff data/thesis-campaign/*.csv.gz --group-by sample --json > campaign.json",
                 "afm table pulloff --input campaign.json",
                 "afm table friction --input data/friction/pc_pc_dry_air.csv data/friction/cfa_cfa_dry_air.csv"}},
      {"reproduce", {"afm reproduce thesis"}},
      {"reproduce thesis",
       {"afm reproduce thesis",
        "afm pulloff data/thesis-campaign/*.csv.gz --group-by sample --json > campaign.json",
        "afm reproduce thesis --campaign-pulloff campaign.json"}},
      {"simulate", {"afm simulate --hamaker 6.5e-20J --tip-radius 20nm --noise 0.05nm -o sim.csv",
                    "afm simulate --humidity 0.4 -o sim.txt"}},
      {"diagnose", {"afm simulate --hamaker 6.5e-20J --tip-radius 20nm --noise 0.05nm --humidity 0.4 -o sim.csv",
                    "afm diagnose sim.csv"}},
      {"dem", {"afm dem pulloff --config data/dem/thesis_pc_air.toml"}},
      {"dem pulloff", {"afm dem pulloff --config data/dem/thesis_pc_air.toml",
                       "afm dem pulloff --config data/dem/thesis_pc_air.toml --asperity-fraction 0 --json"}},
      {"dem convergence", {"afm dem convergence --config data/dem/thesis_pc_air.toml --stiffness 31 310"}},
      {"dem export-lammps", {"afm dem export-lammps --config data/dem/smooth_dmt_lammps.toml -o smooth_dmt.lmp"}},
      {"friction", {"afm friction setpoint data/friction/pc_pc_dry_air.csv"}},
      {"friction setpoint", {"afm friction setpoint data/friction/pc_pc_dry_air.csv",
                             "afm friction setpoint data/friction/*_dry_air.csv --json"}},
      {"friction loop", {"afm friction loop data/examples/lateral_line.csv --calibration 25nN/V"}},
      {"friction wedge", {"afm friction wedge --flat data/examples/wedge_flat.csv --slope data/examples/wedge_slope.csv "
                          "--angle 54.74deg --load 40nN --adhesion 12nN"}},
      {"friction load", {"afm friction load data/friction/load_jkr.csv"}},
      {"friction macro", {"afm friction macro data/friction/shear_pc100.csv"}},
      {"friction compare", {"afm friction compare --micro data/friction/table_a2_friction_particle_pairs.csv "
                            "--macro data/friction/table_b7_macro_friction.csv --alias FA=CFA"}},
      {"friction table", {"afm friction table --input data/friction/pc_pc_dry_air.csv data/friction/cfa_cfa_dry_air.csv"}},
      {"friction generate", {"afm friction generate setpoint --mu 0.05 --seed 7 -o series.csv",
                             "afm friction generate load --seed 4"}},
      {"plot", {"afm plot curve data/samples/silica-sample.csv -o curve.png"}},
      {"plot curve", {"afm plot curve data/samples/silica-sample.csv -o curve.png",
                      "afm plot curve data/samples/silica-sample.csv --separation --force -o curve.svg"}},
      {"plot pulloff", {"afm pulloff data/thesis-campaign/*.csv.gz --group-by sample --json > campaign.json",
                        "afm plot pulloff campaign.json -o pulloff.png"}},
      {"plot hamaker", {"afm plot hamaker -o hamaker.png"}},
      {"plot map", {"afm plot map data/samples/force-map-8x8/*.csv.gz -o map.png",
                    "afm plot map data/samples/force-map-8x8/*.csv.gz --quantity work -o work.svg"}},
      {"plot friction", {"afm plot friction data/friction/pc_pc_dry_air.csv -o setpoint.png",
                         "afm plot friction --load data/friction/load_jkr.csv -o load.png"}},
      {"plot dem", {"afm plot dem --config data/dem/thesis_pc_air.toml -o dem.png"}},
      {"plot diagnose", {"afm simulate --hamaker 6.5e-20J --tip-radius 20nm --noise 0.05nm --humidity 0.4 -o sim.csv",
                         "afm plot diagnose sim.csv -o diagnose.png"}},
      {"report", {"afm report data/samples/force-map-8x8/*.csv.gz -o map.html",
                  "afm report --thesis -o thesis.html"}},
  };
  return t;
}

std::string path_of(const CLI::App& app) {
  std::string path;
  for (const CLI::App* a = &app; a->get_parent() != nullptr; a = a->get_parent())
    path = path.empty() ? a->get_name() : a->get_name() + " " + path;
  return path;
}

}  // namespace

void add_help_examples(CLI::App& app) {
  const std::string path = path_of(app);
  const auto it = table().find(path);
  if (it == table().end()) throw std::logic_error("afm " + path + ": no worked example in tools/afm/examples.cpp");
  std::string text = app.get_footer();
  text += "\n\nExamples (from the repository folder, on the data shipped in data/):";
  for (const auto& line : it->second) text += "\n  " + line;
  app.footer(text);
  for (CLI::App* sub : app.get_subcommands({})) add_help_examples(*sub);
}

}  // namespace afm::cli
