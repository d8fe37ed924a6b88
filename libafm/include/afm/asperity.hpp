// Probe geometry: the equivalent radius of a multi-asperity contact (thesis eq. 3.10),
// asperities found on a topography scan of the probe (peaks, paraboloid fits), and the tip
// radius from parabola fits to grating cross-sections (thesis section 3.2). SI units.
//
// Scans are read from a plain-text height matrix (format in docs/contact.md); the image
// formats of the other readers are not wired in yet.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace afm::asperity {

/// R_eq = (sum_i R_i^2)^(1/2) (thesis eq. 3.10) with its first-order uncertainty
/// u(R_eq)^2 = sum_i (R_i / R_eq)^2 u_i^2 (independent radii; u in the same statement as
/// given, e.g. 95 % half-widths in, 95 % half-width out).
struct EquivalentRadius {
  double radius_m = 0.0;
  double uncertainty_m = 0.0;
};
/// `uncertainties_m` empty or of the same size; radii > 0. InvalidArgument otherwise.
EquivalentRadius equivalent_radius(std::span<const double> radii_m,
                                   std::span<const double> uncertainties_m = {});

/// Least-squares parabola y = a x^2 + b x + c; R = 1/(2|a|) at the vertex (thesis 3.2).
struct ParabolaFit {
  double a = 0.0;  ///< 1/m
  double b = 0.0;
  double c = 0.0;  ///< m
  double radius_m = 0.0;
  double apex_x_m = 0.0;       ///< -b / (2a)
  double rms_residual_m = 0.0;
  std::size_t points = 0;
  bool peak = true;            ///< a < 0: a peak (tip image); a > 0: a valley
};
/// Needs >= 3 points with distinct x and a != 0; InvalidArgument otherwise.
ParabolaFit fit_parabola(std::span<const double> x_m, std::span<const double> y_m);

/// A cross-section of a tip image.
struct Profile {
  std::string name;
  std::vector<double> x_m;
  std::vector<double> y_m;
};

/// Reads profiles from a text file: lines "x y" (blank-, comma- or tab-separated), a blank
/// line or a "# profile NAME" line starts the next profile; "# unit: nm" sets the unit of
/// both columns (default: `default_unit`, e.g. "nm"). ParseError with line and column.
std::vector<Profile> read_profiles(const std::string& path, const std::string& default_unit = "nm");

struct TipRadiusOptions {
  /// Fit only the cap within this height of each profile's top (0: the whole profile).
  double apex_height_m = 0.0;
  void validate() const;
};

/// Tip radius: a parabola per profile, averaged (thesis: two perpendicular sections per
/// grating tip, within 13.5 % of each other).
struct TipRadiusResult {
  std::vector<std::string> names;
  std::vector<ParabolaFit> fits;
  double mean_radius_m = 0.0;
  double std_radius_m = 0.0;       ///< sample standard deviation (0 with one profile)
  double spread_rel = 0.0;         ///< (max - min) / mean
  double ci95_radius_m = 0.0;      ///< Student t 95 % half-width of the mean (0 with one)
};
TipRadiusResult tip_radius(const std::vector<Profile>& profiles, const TipRadiusOptions& options = {});

/// A topography scan: heights z[iy * nx + ix], pixel sizes in x and y.
struct HeightMap {
  std::size_t nx = 0;
  std::size_t ny = 0;
  double pixel_x_m = 0.0;
  double pixel_y_m = 0.0;
  std::vector<double> z_m;
  double at(std::size_t ix, std::size_t iy) const { return z_m[iy * nx + ix]; }
};

/// Reads a plain-text height matrix: one row of heights per line (blank-, comma- or
/// tab-separated), rows along y; header lines "# pixel_size: 2nm" (or pixel_size_x /
/// pixel_size_y) and "# height_unit: nm". Overrides win over the header. ParseError
/// with line and column on a bad cell or ragged rows; MissingMetadata without a pixel size.
struct HeightMapReadOptions {
  std::optional<double> pixel_size_m;
  std::string height_unit;  ///< empty: the header's, else "nm"
};
HeightMap read_height_matrix(const std::string& path, const HeightMapReadOptions& options = {});

struct PeakOptions {
  std::size_t neighbourhood_px = 2;  ///< a peak is the maximum of its (2n+1)^2 window
  std::size_t fit_radius_px = 3;     ///< paraboloid fitted on the disc of this radius
  /// Minimum prominence (peak minus the lowest point of its fit disc); 0 = 5 % of the
  /// scan's height range.
  double min_prominence_m = 0.0;
  std::size_t max_peaks = 100;
  void validate() const;
};

/// One asperity: the apex of a paraboloid z = p0 + p1 x + p2 y + p3 x^2 + p4 x y + p5 y^2
/// fitted around a peak; principal radii from the Hessian, radius_m the mean-curvature
/// radius 2 / (k1 + k2) (the sphere radius for a spherical cap).
struct Asperity {
  std::size_t ix = 0;
  std::size_t iy = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  double height_m = 0.0;
  double radius_m = 0.0;
  double radius_min_m = 0.0;
  double radius_max_m = 0.0;
  double rms_residual_m = 0.0;
};

struct AsperityScanResult {
  std::vector<Asperity> asperities;
  std::vector<std::string> skipped;  ///< peaks not fitted, with the reason
  EquivalentRadius equivalent;       ///< eq. 3.10 over the asperities (no uncertainty)
};
AsperityScanResult find_asperities(const HeightMap& map, const PeakOptions& options = {});

}  // namespace afm::asperity
