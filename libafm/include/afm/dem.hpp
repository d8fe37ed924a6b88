// Soft-sphere discrete element method (DEM) after the MFiX formulation the thesis uses
// (thesis ch. 5, eqs. 5.1-5.11; Cundall & Strack 1979): spheres and planar walls, linear
// spring-dashpot normal contact with damping from the restitution coefficient, tangential
// spring with a Coulomb slider and contact history, rotation, optional gravity, kinematic
// (prescribed-velocity) particles, linear bonds (an ideal cantilever spring), velocity
// Verlet integration, a cell-list neighbour search and a time-step check.
//
// A contact between two particle types (walls have a type too) is composed of slots:
// normal (+ damping), tangential (+ friction), cohesion, and a list of extra pair forces,
// each a small value type; PairModel::validate() checks them together.
//
// The AFM pull-off scenario (thesis section 5.3.1) is at the end of this header.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "afm/curve.hpp"
#include "afm/forces.hpp"

namespace afm::dem {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  friend Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
  friend Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
  friend Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
  friend Vec3 operator*(double s, Vec3 a) { return {s * a.x, s * a.y, s * a.z}; }
  friend Vec3 operator*(Vec3 a, double s) { return {s * a.x, s * a.y, s * a.z}; }
  Vec3& operator+=(Vec3 b) { x += b.x; y += b.y; z += b.z; return *this; }
  Vec3& operator-=(Vec3 b) { x -= b.x; y -= b.y; z -= b.z; return *this; }
};
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(Vec3 a) { return std::sqrt(dot(a, a)); }

// --- contact slots -----------------------------------------------------------------

/// Linear spring-dashpot normal contact, damping from the restitution coefficient
/// (forces::linear_spring_dashpot_force, forces::damping_from_restitution).
struct LinearNormal {
  double stiffness_N_per_m = 0;
  double restitution = 1.0;  ///< in (0, 1]; 1 = elastic
};
/// Hertz elastic contact (forces::hertz_force) with a viscous dashpot from restitution
/// evaluated at the current contact stiffness.
struct HertzNormal {
  double reduced_modulus_Pa = 0;
  double restitution = 1.0;
};
using NormalModel = std::variant<LinearNormal, HertzNormal>;

struct NoTangential {};
/// Tangential spring with history, viscous damping and a Coulomb slider
/// (forces::coulomb_slider_scale; thesis eqs. 5.3-5.4).
struct TangentialSpring {
  double stiffness_N_per_m = 0;
  double friction_coefficient = 0.5;
  double damping_N_s_per_m = 0;
};
using TangentialModel = std::variant<NoTangential, TangentialSpring>;

struct NoCohesion {};
/// MFiX van der Waals cohesion (forces::mfix_vdw_sphere_sphere_force / _sphere_wall_force).
struct VdwCohesion {
  double hamaker_J = 0;
  double inner_cutoff_m = forces::kDefaultCutoff_m;
  double outer_cutoff_m = 100e-9;
  double asperity_radius_m = 0;   ///< the MFiX bracket; 0 = smooth
  double radius_fraction = 1.0;   ///< the plain alternative: vdW of f R (1 = off)
};
using CohesionModel = std::variant<NoCohesion, VdwCohesion>;

/// Extra pair forces (the effects the diagnosis adds).
struct DoubleLayerForce {
  double debye_length_m = 10e-9;
  double potential_i_V = -0.05, potential_j_V = -0.05;
  double relative_permittivity = 78.5;
  bool constant_charge = false;
  double range_m = 0;  ///< interaction cut-off; 0 = 10 Debye lengths
};
struct CapillaryForce {
  double surface_tension_N_per_m = 0.072;
  double contact_angle_rad = 0;
  double volume_m3 = 1e-24;  ///< range = the rupture distance
};
/// Viscous drag on the relative normal motion, b = 6 pi eta R (c + R/D).
struct DragForce {
  double viscosity_Pa_s = 1e-3;
  double drag_coefficient = 1.0;
  double range_m = 1e-6;
};
using PairForce = std::variant<DoubleLayerForce, CapillaryForce, DragForce>;

/// Everything that acts between two types.
struct PairModel {
  NormalModel normal = LinearNormal{};
  TangentialModel tangential = NoTangential{};
  CohesionModel cohesion = NoCohesion{};
  std::vector<PairForce> extras;
  /// Checks each slot and their combination; messages name both parts, e.g.
  /// "PairModel(tip, wall): cohesion.outer_cutoff_m = 1e-10 and cohesion.inner_cutoff_m =
  /// 1.65e-10. Violated constraint: outer > inner". `context` names the pair.
  void validate(const std::string& context = "PairModel") const;
  /// Largest gap at which any slot acts (0 = contact only).
  double range_m() const;
};

// --- bodies --------------------------------------------------------------------------

struct Particle {
  Vec3 position_m, velocity_m_per_s, angular_velocity_rad_per_s;
  double radius_m = 0;
  double mass_kg = 0;
  int type = 0;
  bool kinematic = false;  ///< moves at its velocity whatever the forces
  // Filled by the solver:
  Vec3 force_N, torque_N_m;
};

/// An infinite plane through `point` with unit outward `normal` (particles live on the
/// normal's side).
struct Wall {
  Vec3 point_m;
  Vec3 normal{0, 0, 1};
  int type = 0;
};

/// A linear spring between two particle centres: F = k (|r| - L0) + c d|r|/dt (the ideal
/// cantilever of the direct AFM model).
struct Bond {
  std::size_t i = 0, j = 0;
  double stiffness_N_per_m = 0;
  double rest_length_m = 0;
  double damping_N_s_per_m = 0;
};

enum class TimeStepCheck { error, warn, off };

struct Settings {
  double time_step_s = 1e-9;
  Vec3 gravity_m_per_s2{0, 0, 0};  ///< e.g. {0, 0, -9.81}; off by default
  /// Contacts must be resolved by at least this many steps: dt <= t_c / steps_per_contact
  /// with t_c = pi sqrt(m_eff / k_n) (MFiX recommends 50).
  double steps_per_contact = 50.0;
  TimeStepCheck time_step_check = TimeStepCheck::error;
  /// Neighbour-list skin; the list is rebuilt when a particle moved more than half of it.
  /// 0 = automatic (5 % of the largest radius).
  double skin_m = 0;
};

/// Pairs (i < j) whose surface gap is below `range_m`, from a cell list (O(N)).
std::vector<std::pair<std::size_t, std::size_t>> neighbour_pairs_cell_list(const std::vector<Vec3>& positions,
                                                                            const std::vector<double>& radii,
                                                                            double range_m);
/// The same by checking every pair (O(N^2)); for tests.
std::vector<std::pair<std::size_t, std::size_t>> neighbour_pairs_brute_force(const std::vector<Vec3>& positions,
                                                                              const std::vector<double>& radii,
                                                                              double range_m);

/// A DEM system. Types 0..n-1 name particle and wall materials; interactions exist only
/// between type pairs given a PairModel.
class System {
 public:
  explicit System(Settings settings = {});
  ~System();
  System(System&&) noexcept;
  System& operator=(System&&) noexcept;

  std::size_t add_particle(const Particle& p);
  std::size_t add_wall(const Wall& w);
  std::size_t add_bond(const Bond& b);
  /// Sets the model between types a and b (symmetric).
  void set_pair_model(int type_a, int type_b, PairModel model);
  /// Names a type in messages (time-step and model errors); it changes nothing else.
  void set_type_name(int type, std::string name);

  /// Validates every pair model and the time step against the contact duration of every
  /// particle-particle and particle-wall type pair present; throws InvalidArgument
  /// ("DEM time step: dt = 2.5e-09 s exceeds t_c/50 = 1.2e-09 s for (tip, wall): k_n =
  /// 620 N/m, m_eff = 1.3e-11 kg") or records a warning (TimeStepCheck::warn).
  /// Called by the first step(); call it yourself to fail early.
  void validate();
  const std::vector<std::string>& warnings() const;

  void step();
  void run(std::size_t steps);
  /// Recomputes forces at the current state without moving (for inspection and tests).
  void compute_forces();

  std::vector<Particle>& particles();
  const std::vector<Particle>& particles() const;
  const std::vector<Wall>& walls() const;
  const Settings& settings() const;
  double time_s() const;
  /// Translational + rotational kinetic energy of the non-kinematic particles [J].
  double kinetic_energy() const;
  /// Elastic energy stored in the linear normal springs, tangential springs and bonds [J].
  double elastic_energy() const;
  /// Number of neighbour-list rebuilds so far.
  std::size_t rebuilds() const;

 private:
  struct Impl;
  Impl* impl_;
};

// --- the AFM pull-off scenario -------------------------------------------------------

enum class CantileverModel {
  three_particle,  ///< thesis: piezo -> spring particle (stiffness k) -> tip particle
  ideal_spring,    ///< the tip particle on an ideal spring (Bond) from a kinematic piezo
};

/// Thesis section 5.3.1 defaults (shared/data/thesis/dem_pulloff_setup.csv).
struct PulloffScenario {
  CantileverModel model = CantileverModel::three_particle;
  double particle_diameter_m = 20e-6;
  double particle_density_kg_per_m3 = 3150;
  double time_step_s = 2.5e-9;
  double speed_m_per_s = 1e-6;
  double cantilever_stiffness_N_per_m = 0.31;   ///< the spring particle / ideal spring
  /// Piezo and tip particle stiffness (three-particle model); the thesis varies it
  /// 0.31 .. 310 N/m. Each particle acts as a spring 2 k_i across its radius, so a
  /// contact has 1/k_n = 1/(2 k_i) + 1/(2 k_j) and the chain 1/(2 k_p) + 1/k + 1/(2 k_t).
  double piezo_tip_stiffness_N_per_m = 310;
  double hamaker_tip_sample_J = 0.111e-20;
  double hamaker_model_J = 1.110e-20;           ///< glue between the model particles
  double inner_cutoff_m = 0.165e-9;
  double outer_cutoff_m = 100e-9;
  /// Roughness of the tip-sample contact: asperity radius = fraction x particle radius.
  /// 0 = smooth. The thesis: 0.332.
  double asperity_fraction = 0.332;
  bool radius_fraction_model = false;  ///< use the plain radius fraction instead of the bracket
  double restitution_tip_wall = 0.5;
  double restitution_model = 0.3;      ///< between model particles (damps the chain)
  double spring_damping_ratio = 0.3;   ///< ideal-spring model: c = 2 zeta sqrt(m k)
  /// Tip-wall contact stiffness; 0 = 2 x the tip stiffness (a rigid wall against the tip
  /// particle's half-spring); in the ideal-spring model 0 = 1000 k.
  double tip_wall_stiffness_N_per_m = 0;
  double start_gap_m = 10e-9;
  double press_travel_m = 20e-9;
  /// Retract to this distance beyond the start; 0 = automatic (1.3 x the predicted
  /// pull-off deflection + 5 nm).
  double retract_beyond_m = 0;
  double output_spacing_m = 0.05e-9;  ///< one curve sample per this piezo travel
  bool gravity = false;
  std::string probe = "PC particle (20 um)", sample = "PC", environment = "air";

  void validate() const;
  /// 1/(1/(2 k_p) + 1/k + 1/(2 k_t)) for the three-particle model, else k.
  double chain_stiffness() const;
  /// The tip-wall contact stiffness actually used.
  double contact_stiffness() const;
  /// Tip-sample pull-off force predicted by the cohesion law (smooth: A R/(6 D0^2)).
  double predicted_pulloff_force() const;
};

struct PulloffRun {
  ForceCurve curve;  ///< approach + retract, deflection in metres, native metadata filled in
  double pulloff_deflection_m = 0;  ///< simple min-minus-baseline of the retract
  double pulloff_force_N = 0;       ///< k x pulloff_deflection_m
  double snap_in_force_N = 0;       ///< k x (approach baseline - approach minimum)
  std::size_t steps = 0;
  double wall_s = 0;
  double ns_per_step = 0;
  /// Process CPU time of the run (std::clock) and per step: the figure that does not
  /// depend on how busy the machine is.
  double cpu_s = 0;
  double cpu_ns_per_step = 0;
  std::vector<std::string> warnings;
};

/// Called from the run's own thread with the fraction of the work done (0..1, rising), a
/// few hundred times per run; for a progress display. Empty: not called.
using ProgressFn = std::function<void(double fraction)>;

/// Runs the scenario. Throws InvalidArgument on bad parameters (including the time step).
PulloffRun run_pulloff(const PulloffScenario& s, const ProgressFn& progress = {});

/// Convergence of the three-particle model to the ideal spring (thesis Fig. 5.6): the
/// scenario run with the ideal-spring model once, then with the three-particle model at
/// each piezo/tip particle stiffness. Each run's time step is capped at 0.9 t_c/50 of its
/// tip-wall contact so the stiffest particles stay resolved.
struct ConvergencePoint {
  double piezo_tip_stiffness_N_per_m = 0;
  double time_step_s = 0;                ///< the time step used (capped as above)
  double pulloff_deflection_m = 0;
  double ratio_to_ideal_spring = 0;      ///< pull-off deflection / the ideal spring's
  std::size_t steps = 0;
  double wall_s = 0;
};
struct ConvergenceStudy {
  double cantilever_stiffness_N_per_m = 0;
  double ideal_spring_pulloff_deflection_m = 0;  ///< the reference (ideal-spring DEM run)
  std::size_t ideal_spring_steps = 0;
  double ideal_spring_wall_s = 0;
  std::vector<ConvergencePoint> points;          ///< in the order of `stiffness_N_per_m`
};
/// Runs the study over `base` (its model is ignored). Throws InvalidArgument for a
/// non-positive stiffness (before any run) and on bad scenario parameters.
/// `progress` gets the fraction of the study's time steps done.
ConvergenceStudy convergence_study(const PulloffScenario& base, const std::vector<double>& stiffness_N_per_m,
                                   const ProgressFn& progress = {});

/// The curve the quasi-static simulator gives for the same scenario (same force laws,
/// same chain and contact stiffness, same travel), for cross-checks.
ForceCurve quasi_static_pulloff(const PulloffScenario& s, std::size_t points = 4000);

/// Reads a scenario from a TOML file (keys in docs/dem.md) over `base`. Values are
/// numbers in SI or strings with a unit ("20um", "0.111e-20J", "1um/s"). Unknown keys and
/// wrong types are ParseErrors naming the key, line and column.
PulloffScenario read_pulloff_scenario(const std::string& toml_file, PulloffScenario base = {});

/// A scenario matching a measured curve: k (spring_constant), R (tip_radius, particle
/// diameter 2R), A (hamaker), D0 (cutoff_distance), speed (velocity) and the z range
/// (approach start to the approach minimum = start gap, the rest = press travel; the
/// retract minimum z sets how far the retract goes). Missing k, R, A -> MissingMetadata.
PulloffScenario scenario_from_curve(const ForceCurve& curve, PulloffScenario base = {});

/// LAMMPS input reproducing the scenario (ideal spring, smooth DMT cohesion with the
/// same surface energy gamma = A/(24 pi D0^2)): pair style granular, fix wall/gran
/// granular dmt, fix spring couple. Writes tip and piezo z every `output_every` steps
/// to `dump_file` as "step z_tip z_piezo". See docs/dem.md.
struct LammpsExport {
  std::string input;
  std::size_t steps = 0;
  std::size_t output_every = 0;
};
LammpsExport export_lammps(const PulloffScenario& s, const std::string& dump_file);

/// Reads the file written by the exported input and turns it into a ForceCurve.
ForceCurve read_lammps_output(const PulloffScenario& s, const std::string& dump_file);

/// The LAMMPS executable on PATH (lmp, lmp_serial, lmp_mpi; AFM_LAMMPS overrides), or
/// nullopt.
std::optional<std::string> find_lammps_executable();

struct LammpsRun {
  ForceCurve curve;
  double pulloff_deflection_m = 0;  ///< same simple min-minus-baseline rule as ours
  double wall_s = 0;                ///< LAMMPS process wall time (start-up included)
  double cpu_s = 0;                 ///< its CPU time (user + system, from getrusage)
  std::size_t steps = 0;
  std::string executable;
};
/// Exports the scenario, runs LAMMPS on it in `work_dir` and reads the result. Throws
/// Error when LAMMPS is absent or fails (its exit status and the log path in the message).
/// The executable is find_lammps_executable()'s.
LammpsRun run_lammps(const PulloffScenario& s, const std::string& work_dir);
/// The same with the executable given (a path, or a name looked up on PATH). It is started
/// with posix_spawnp and an explicit argv `EXE -in INPUT -log LOG -screen none -nocite`
/// (no shell, the calling process is never forked); a program that cannot be started,
/// dies on a signal or exits non-zero throws Error naming it and the status.
LammpsRun run_lammps(const PulloffScenario& s, const std::string& work_dir, const std::string& executable);

}  // namespace afm::dem
