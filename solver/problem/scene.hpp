#pragma once
// The validated, TOML-free description of a problem. Only the deck reader builds it;
// everything downstream reads it.

#include <array>
#include <cstddef>
#include <glm/vec3.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "quadrature/product_quadrature.hpp"

namespace ordinate {

enum class Units { natural, si };

/// Speed of light and Planck's constant in the deck's unit system.
struct PhysicalConstants {
  double c;
  double h;
  static PhysicalConstants of(Units u) {
    return u == Units::natural ? PhysicalConstants{1.0, 1.0}
                               : PhysicalConstants{299792458.0, 6.62607015e-34};
  }
};

enum class SpatialScheme { step, diamond };
/// The value refraction's direction faces carry: reconstructed in the upwind direction
/// cell (terms/angular_reconstruction.hpp), or the upwind cell's average (first order).
enum class AngularScheme { second_order, upwind };

/// How the scattering (and lagged-boundary) fixed point is solved: plain source
/// iteration, source iteration with a diffusion correction (DSA), GMRES with the sweep
/// as operator and DSA as right preconditioner, or automatic: GMRES when there is
/// scattering, plain sweeps otherwise (a graded index or lagged faces alone usually
/// converge in a few sweeps, and a Krylov basis of whole angular fluxes is costly).
enum class Acceleration { none, dsa, gmres, automatic };

/// How a run across ranks writes a time level: one .vti gathered on rank 0, or a .pvti
/// whose pieces each rank writes; automatic: pieces above kGatheredCellsAtMost cells.
enum class OutputPieces { automatic, gathered, per_rank };
inline constexpr std::size_t kGatheredCellsAtMost = 64 * 64 * 64;

/// Values on a uniform image (a .vti file's cell or point data), sampled at points by the
/// nearest sample or trilinearly (clamped at the image's edge).
struct SampledField {
  std::array<std::size_t, 3> count{1, 1, 1};
  glm::dvec3 first{0.0}, spacing{1.0};  // position of sample (0, 0, 0) and the step
  std::vector<double> values;           // x fastest
  bool trilinear = false;
  double at(const glm::dvec3& p) const;
};

/// A material field: a constant or a muparser expression in x, y, z, nu (and, for a
/// source, the direction: mu, phi of the quadrature frame or components ox, oy, oz; for
/// the index of a transient problem, the time t). `origin`
/// ("deck.toml:12 (region 2, sigma_a)") names where it came from for error messages.
struct FieldSpec {
  double constant = 0.0;
  std::string expression;  // empty: the constant applies
  std::string origin;
  bool directional = false;          // uses mu, phi, ox, oy or oz (only `source` and `initial` may)
  bool time_dependent = false;       // uses t (transient problems)
  bool frequency_dependent = false;  // uses nu
  std::shared_ptr<const SampledField> sampled;  // set: values from an image file
  bool is_expression() const { return !expression.empty(); }
};

/// [output] probe_method: a probe's value interpolated between cell centres, or gathered
/// along curved rays from the point itself (solver/rays/final_gather.hpp); automatic:
/// gathered where ray effects are expected (the first-collision method is on) and the
/// medium scatters.
enum class ProbeMethod { interpolate, final_gather, automatic };

enum class ShapeKind { everywhere, box, sphere, cylinder };

struct ShapeSpec {
  ShapeKind kind = ShapeKind::everywhere;
  glm::dvec3 lower{0.0}, upper{0.0};  // box
  glm::dvec3 center{0.0};             // sphere, cylinder (a point on the axis)
  double radius = 0.0;                // sphere, cylinder
  int axis = 2;                       // cylinder axis (0 x, 1 y, 2 z)
  bool contains(const glm::dvec3& p, int dimension) const;
  /// How much of the cell [lo, hi] (its first `dimension` axes) the shape holds, and the
  /// centroid of that part (where the region's fields are evaluated for the cell).
  struct Share {
    double fraction;
    glm::dvec3 centroid;
  };
  /// Exact for boxes. A sphere's or cylinder's cell is wholly in or out where its nearest
  /// and farthest points say so; a cell its surface cuts is sampled on a regular
  /// sub-grid (16 points per axis, 8 in 3D): a fraction to ~1e-3 of the cell.
  Share share_of_cell(const glm::dvec3& lo, const glm::dvec3& hi, int dimension) const;
};

/// A region sets the fields it names in the cells its shape covers, later regions over
/// earlier ones; a cell it covers in part mixes its values with what lies under it by
/// the covered fraction (Scene::volume_fractions; else by the cell centre alone).
struct RegionSpec {
  ShapeSpec shape;
  std::optional<FieldSpec> sigma_a, sigma_s, source;
  std::optional<FieldSpec> temperature;       // thermal emission sigma_a eta^2 B_nu(T)
  std::optional<FieldSpec> eta;               // index of refraction (x, y, z)
  std::optional<double> henyey_greenstein_g;  // set: phase named; 0 = isotropic
  std::string origin;                         // "region 2"
  std::string origin_line;                    // "deck.toml:14"
};

enum class FaceKind { vacuum, reflective, periodic, isotropic, beam };

/// Face order used everywhere: xmin, xmax, ymin, ymax, zmin, zmax (face = 2 axis + side).
inline constexpr std::array<const char*, 6> kFaceNames{"xmin", "xmax", "ymin",
                                                       "ymax", "zmin", "zmax"};

struct BoundarySpec {
  FaceKind kind = FaceKind::vacuum;
  double radiance = 0.0;              // isotropic: incoming spectral radiance L_in
  std::optional<double> temperature;  // isotropic: a wall at T instead of L_in
  /// isotropic with a temperature: a grey, diffuse wall emits emissivity B and reflects
  /// (1 - emissivity) of what reaches it diffusely; one value, or one per bin.
  std::vector<double> emissivity{1.0};
  /// Set where the face's value varies along it: an expression in x, y, z (and nu, except
  /// for a temperature) for the isotropic radiance, the wall temperature (`temperature`
  /// then holds 0 as the mark of a thermal wall) or the beam's flux, evaluated at each
  /// face cell's centre on the face.
  std::optional<FieldSpec> varying;
  double emissivity_of(std::size_t bin) const {
    return emissivity.size() == 1 ? emissivity[0] : emissivity[bin];
  }
  bool grey() const {
    for (double e : emissivity)
      if (e != 1.0) return true;
    return false;
  }
  double normal_flux = 0.0;   // beam: spectral flux F through the face
  glm::dvec3 direction{0.0};  // beam: unit direction, pointing into the domain
  std::optional<std::pair<glm::dvec3, glm::dvec3>>
      window;  // beam: lit part of the face (box corners)
};

enum class TimeScheme { backward_euler, bdf2 };

/// [solver] first_collision: the uncollided flux of volume sources by ray tracing.
enum class FirstCollisionMode { automatic, on, off };

/// The most time steps a run may take (they are counted in an int).
inline constexpr double kMaxTimeSteps = 1e9;

/// Transient runs: implicit steps of equal length from start to end.
struct TimeSpec {
  bool transient = false;
  double start = 0.0, end = 0.0;
  double step = 0.0;  // 0: from cfl
  double cfl = 0.0;   // step = cfl * min spacing / c
  TimeScheme scheme = TimeScheme::backward_euler;
  std::optional<FieldSpec> initial;  // spectral radiance at start; empty: vacuum
  int output_every = 1;
  int checkpoint_every = 0;  // steps between checkpoints (NAME.checkpoint); 0: none
};

struct AverageSpec {
  std::string name;
  glm::dvec3 lower{0.0}, upper{0.0};
  std::optional<double> reference;  // exact G average, for studies
};

/// A line-out: `points` samples evenly from `from` to `to` (both ends included), written
/// as CSV with every moment (and each bin's G and u where `per_bin`).
struct LineSpec {
  std::string name;
  glm::dvec3 from{0.0}, to{0.0};
  int points = 101;
  bool per_bin = false;
};

/// [[output.camera]]: the radiance reaching a camera, one backward curved ray per pixel
/// (solver/rays/camera.hpp). The image's columns run along right = look x up, its rows
/// along up (up made orthogonal to look).
struct CameraSpec {
  std::string name;
  bool perspective = false;
  glm::dvec3 position{0.0}, look{1.0, 0.0, 0.0}, up{0.0, 0.0, 1.0};
  double width = 1.0;  // orthographic: the image's extent along right
  double fov = 40.0;   // perspective: the full angle along right, degrees
  std::array<int, 2> pixels{64, 64};
  std::string origin;  // "deck.toml:12"
};

/// The most terms that can be registered: the balance keeps their removals in a fixed
/// array, so that it stays trivially copyable (checkpoints store it as bytes).
inline constexpr std::size_t kMaxRegisteredTerms = 8;

/// A registered term's deck table as read: its numbers by key and where the table is.
struct DeckTermTable {
  std::string section;
  std::map<std::string, double> numbers;
  std::string origin;  // "deck.toml:12"
};

struct Scene {
  std::string deck_path;
  /// The deck's text where it came as text, not a file (Python's dict decks): what the
  /// checkpoint fingerprint hashes and the companion runs re-read in place of the file.
  std::string deck_text;
  std::string name = "ordinate";
  Units units = Units::natural;

  int dimension = 1;
  std::array<std::size_t, 3> cells{1, 1, 1};
  std::array<double, 3> lower{0.0, 0.0, 0.0}, upper{1.0, 1.0, 1.0};

  int n_mu = 8, n_phi = 8;
  quadrature::PolarAxis polar_axis = quadrature::PolarAxis::z;
  /// [angles] inflow_flux: "exact" scales every isotropic, thermal and diffusely
  /// reflected inflow so that its half-range flux is exactly pi L (J for a reflection) on
  /// any quadrature; "quadrature" lets L enter as it is (flux sum w |w.n| L), which keeps
  /// an isothermal enclosure an exact discrete equilibrium.
  bool exact_inflow_flux = true;
  /// [grid] volume_fractions: a region covers each cell by the fraction of its volume
  /// inside the region's shape (coefficients mixed by that fraction), not in or out by the
  /// cell centre, so that a shape keeps its true volume on any grid.
  bool volume_fractions = true;

  std::vector<double> frequency_edges{0.5, 1.5};
  /// Inelastic scattering: photons scattered in bin g' land in bin g with probability
  /// redistribution[g' * bins + g] (rows sum to 1). Empty: elastic.
  std::vector<double> redistribution;

  std::vector<RegionSpec> regions;
  std::array<BoundarySpec, 6> boundaries{};

  TimeSpec time;
  bool refraction_forced_off = false;  // [effects] refraction = "off"
  /// The tables of registered terms the deck has (solver/terms/registry.hpp).
  std::vector<DeckTermTable> deck_terms;

  SpatialScheme scheme = SpatialScheme::step;
  AngularScheme angular_scheme = AngularScheme::second_order;  // [solver] angular_scheme
  double tolerance = 1e-8;
  int max_iterations = 1000;
  int scattering_order = 8;             // Legendre order kept for Henyey–Greenstein phases
  bool scattering_order_given = false;  // false: chosen by accuracy (app/cost_estimate.hpp)
  std::string scattering_order_note;    // why the order is what it is, when it was chosen
  Acceleration acceleration = Acceleration::automatic;
  int krylov_restart = 30;
  std::string petsc_options;
  std::array<int, 3> process_grid{0, 0, 0};  // [parallel] ranks per axis; 0: PETSc decides
  int pipeline_items = -1;  // [parallel] sweep items between messages; 0: a whole group; -1: chosen
  int pipeline_slabs =
      -1;  // [parallel] slabs of the last axis swept and sent on in turn; -1: chosen
  /// A block of a distributed run (solver/app/distributed.cpp): eta [bin][face cell] at
  /// the faces it shares with another rank's block, such that eta^2 is the two cells'
  /// mean, as the whole grid's interior faces have it; empty: a wall of the scene's own.
  std::array<std::vector<double>, 6> shared_face_eta;
  bool scattering_elsewhere =
      false;                      // a block whose scene scatters in other blocks (MaterialFields)
  bool graded_elsewhere = false;  // a block whose scene's index varies in space (MaterialFields)
  /// A block of a distributed run: what the whole domain's faces imply, which a block's
  /// own faces (some of them faces between ranks) cannot tell.
  struct DomainFaces {
    std::string lag_reason;  // why inflow is lagged between passes; empty: it is not
    bool closed = false;     // no face of the domain lets photons in or out
  };
  std::optional<DomainFaces> domain_faces;
  std::string process_grid_where;  // "deck:line: key 'parallel.ranks'" when the deck sets it  //
                                   // PETSc's own options for its solvers ("-transport_ksp_monitor")
  FirstCollisionMode first_collision = FirstCollisionMode::automatic;
  std::string first_collision_where;  // "deck:line: solver.first_collision" when the deck sets it
  double first_collision_tolerance = 1e-2;  // relative quadrature tolerance of G_u at cell centres
  bool error_estimate =
      false;  // [solver] error_estimate = "companions": error bars from coarser runs

  bool write_vtk = true;
  OutputPieces pieces = OutputPieces::automatic;
  bool per_bin_moments = false;
  /// [output] wall_maps: NAME_wall_<face>.csv, each boundary face's fluxes per face cell.
  bool wall_maps = false;
  std::vector<glm::dvec3> probes;
  ProbeMethod probe_method = ProbeMethod::automatic;  // [output] probe_method
  std::string probe_method_where;  // "deck:line: key 'output.probe_method'" when the deck sets it
  std::vector<double> probe_references;  // exact G at each probe (optional), for studies
  double reference_tolerance = 1e-3;     // relative; what the deck's own check accepts
  std::vector<AverageSpec> averages;
  std::vector<LineSpec> lines;
  std::vector<CameraSpec> cameras;
  /// [output] target: the outputs --target-error bounds ("probe 2", "average core",
  /// "absorption", "outflow xmax"); empty: every probe and average.
  std::vector<std::string> targets;
};

}  // namespace ordinate
