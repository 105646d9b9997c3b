// Scene files: the one place where a scene JSON document is parsed and validated
// (docs/scene-format.md is the schema). Everything downstream trusts a Scene.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "tait/sim/effects.h"

namespace tait::sim {

using Vec3 = std::array<double, 3>;

/// Surface tension models (material.surface_tension.model).
enum class SurfaceTensionModel {
  akinci,          ///< Akinci, Akinci & Teschner 2013: cohesion spline C(r) and curvature term
  becker_teschner, ///< Becker & Teschner 2007 eq. 13: cohesion a_i = -k sum_j x_ij W_ij
};

/// Smoothing kernels. cubic_spline: one kernel for density, gradient and (Brookshaw) Laplacian;
/// muller: poly6 for density, spiky for the pressure gradient, viscosity kernel for the Laplacian.
enum class KernelFamily { cubic_spline, muller };

/// Discretisation of the pressure force.
enum class PressureForm {
  /// f_i = -sum_j (p_i + p_j)/2 m_j/rho_j grad W_ij (lecture, Mueller et al. 2003 eq. 10)
  average,
  /// a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij (Monaghan 1992, Becker & Teschner
  /// 2007 eq. 6)
  density_weighted,
};

/// The pressure solve (solver.pressure_solver).
enum class PressureSolverKind {
  /// Weakly compressible SPH (Becker & Teschner 2007): the Tait equation gives the pressure from
  /// the density; the time step follows the speed of sound.
  wcsph,
  /// Divergence-free SPH (Bender & Koschier 2015, 2017): a constant-density and a divergence-free
  /// solve make the fluid incompressible to a tolerance; the time step follows the flow speed.
  dfsph,
};

/// DFSPH's default target for the constant-density solve: the mean predicted compression
/// max(rho*/rho0 - 1, 0) over the fluid after the solve (docs/scene-format.md gives the
/// measurement behind it).
inline constexpr double kDefaultDensityTolerance = 0.001;
/// DFSPH's default target for the divergence-free solve: the mean max(Drho/Dt, 0) dt / rho0, the
/// compression the velocity field would cause in one step (SPlisHSPlasH's default too).
inline constexpr double kDefaultDivergenceTolerance = 0.001;
/// DFSPH's iteration caps: a solve that reaches them warns, naming the step (100 is ten times the
/// iterations the corner dam break needs at the default tolerances).
inline constexpr int kDefaultMaxDensityIterations = 100;
inline constexpr int kDefaultMaxDivergenceIterations = 100;

/// Floating-point type of the hot particle arrays.
enum class Precision { single_precision, double_precision };

/// A block of fluid: an axis-aligned box or a sphere, with an initial velocity.
struct FluidBlock {
  enum class Shape { box, sphere } shape = Shape::box;
  Vec3 min{}, max{}; ///< box corners, m
  Vec3 center{};     ///< sphere centre, m
  double radius = 0; ///< sphere radius, m
  Vec3 velocity{};   ///< initial velocity, m/s
  /// True when the point lies in the block (box: half-open [min, max); sphere: closed ball).
  bool contains(const Vec3& p) const;
};

/// Fluid material and equation of state.
struct Material {
  double rest_density = 1000.0; ///< rho0, kg/m^3
  double viscosity = 0.0;       ///< dynamic viscosity mu, Pa s
  double exponent = 7.0;        ///< Tait gamma (dimensionless)
  /// Tait stiffness k, Pa. With WCSPH always filled by parse_scene from whichever of stiffness,
  /// speed_of_sound or density_error the scene gave; 0 with DFSPH (no equation of state).
  double stiffness = 0.0;
  double speed_of_sound = 0.0;  ///< c_s = sqrt(gamma k / rho0), m/s (WCSPH; 0 with DFSPH)
  std::string stiffness_source; ///< "stiffness", "speed_of_sound", "density_error" ("" for DFSPH)
  bool clamp_negative_pressure = true; ///< p = max(p, 0): no tensile pull at the free surface
  double artificial_viscosity = 0.0;   ///< Monaghan alpha (dimensionless), when that effect is on
  /// Dynamic viscosity of the fluid-wall coupling, Pa s, when the effect wall_friction is on
  /// (the fluid's own viscosity makes the walls about as sticky as the fluid is viscous).
  double wall_friction = 0.0;
  /// Surface tension model and coefficient, when that effect is on: akinci's gamma in
  /// m^4/(kg s^2) (F_ij = -gamma m_i m_j C(r) x_ij/r - gamma m_i (n_i - n_j), Akinci et al. 2013
  /// eqs. 1, 5), becker_teschner's k in m^3/s^2 (a_i = -k sum_j x_ij W_ij, eq. 13). Exactly one
  /// of the coefficient and the target sigma is given (the other stays 0): with sigma, N/m, the
  /// solver takes the coefficient that surface_tension_sigma() says gives it at this spacing.
  SurfaceTensionModel surface_tension_model = SurfaceTensionModel::akinci;
  double surface_tension = 0.0;
  double surface_tension_target_sigma = 0.0;
  /// Expected largest speed, m/s: with WCSPH's density_error (eta), c_s = v_max / sqrt(eta); with
  /// DFSPH, the artificial viscosity's signal speed is v_max itself. Always
  /// filled by parse_scene (the scene's value, else the dam-break front speed plus 3 x the fastest
  /// block's initial speed, or 0 when the scene has no gravity or motion to estimate it from).
  double max_speed = 0.0;
};

/// Target density error eta when a scene names no stiffness (material.density_error): Becker &
/// Teschner 2007's 1%, the compression at which a WCSPH fluid still looks incompressible.
inline constexpr double kDefaultDensityError = 0.01;

/// DFSPH's default time.force_factor: the constant-density solve removes what the non-pressure
/// accelerations compress in one step, and its Jacobi iterations keep up only while that is a
/// small fraction of the spacing (a_max dt^2 / h within ~1%). Measured in a resting 0.3 m tank at
/// a 1 cm spacing: dt = 0.0035 s (factor 0.11) settles, 0.005 s (0.16) is crushed 40% at the
/// floor within 0.02 s; 0.1 leaves a margin. WCSPH's 0.25 stays its default.
inline constexpr double kDfsphForceFactor = 0.1;

/// Time stepping.
struct TimeSettings {
  double duration = 1.0;         ///< simulated time, s
  double fps = 30.0;             ///< frames per second, 1/s
  double cfl = 0.4;              ///< CFL number lambda in dt <= lambda h / (c_s + v_max)
  double force_factor = 0.25;    ///< dt <= force_factor sqrt(h / a_max) (Monaghan 1992);
                                 ///< kDfsphForceFactor by default with DFSPH
  double viscous_factor = 0.125; ///< dt <= viscous_factor h^2 rho0 / mu (Monaghan 1992)
  /// dt <= capillary_factor sqrt(rho0 h^3 / (2 pi sigma)) with surface tension on, sigma
  /// from surface_tension_sigma() (the capillary-wave limit of Brackbill, Kothe & Zemach 1992;
  /// Morris 2000 uses 0.25 in SPH): the step resolves the fastest capillary wave the particles
  /// can carry.
  double capillary_factor = 0.25;
  double dt_min = 1e-7;  ///< floor of the time step, s (a warning when hit)
  double dt_max = 0.005; ///< ceiling of the time step, s
  /// Number of frames including frame 0 (the initial state): round(duration fps) + 1.
  int frame_count() const;
};

/// Numerical method choices.
struct SolverSettings {
  KernelFamily kernel = KernelFamily::cubic_spline;
  PressureForm pressure_form = PressureForm::density_weighted;
  Precision precision = Precision::single_precision;
  double support_radius = 2.0; ///< kernel support radius in particle spacings
  PressureSolverKind pressure_solver = PressureSolverKind::wcsph;
  /// DFSPH only: the constant-density solve's target, a fraction (mean predicted compression).
  double density_tolerance = kDefaultDensityTolerance;
  /// DFSPH only: the divergence-free solve's target, a fraction (mean compression rate x dt).
  double divergence_tolerance = kDefaultDivergenceTolerance;
  int max_density_iterations = kDefaultMaxDensityIterations;       ///< DFSPH only
  int max_divergence_iterations = kDefaultMaxDivergenceIterations; ///< DFSPH only
};

/// The scene's name of a pressure solver ("wcsph", "dfsph").
const char* pressure_solver_name(PressureSolverKind kind);

/// A mesh collider (scene "colliders"): a solid read from a mesh file (anything assimp
/// reads: OBJ, STL, PLY, glTF), placed as p = translation + R (scale p_file), R = Rz Ry Rx.
/// Its surface becomes Akinci boundary particles (with the effect "walls"), fluid is not sampled
/// inside it, and a particle that still gets in is put back out (counted as a wall clamp).
/// A key of a moving collider's motion (colliders[i].motion): at `time` the solid is moved by
/// `translation` and turned by `rotation` about its placed origin (the collider's translation),
/// on top of its placement. Between keys both are linear in time (the rotation's three angles
/// each), before the first key and after the last they stay at that key's.
struct ColliderKey {
  double time = 0;    ///< s
  Vec3 translation{}; ///< m
  Vec3 rotation{};    ///< degrees about the fixed x, then y, then z axis through the placed origin
};

struct ColliderSpec {
  std::string mesh;   ///< mesh file; a relative path is taken from the scene file's folder
  Vec3 translation{}; ///< m
  Vec3 rotation{};    ///< degrees about the fixed x, then y, then z axis
  double scale = 1.0; ///< uniform, file units -> m
  /// Keys in increasing time; empty = a static solid.
  std::vector<ColliderKey> motion;
  bool moving() const { return !motion.empty(); }
};

/// An emitter (scene "emitters"): a nozzle that adds fluid particles at its opening, layer by
/// layer at the particle spacing, moving at `velocity` (the nozzle faces along it), from `start`
/// to `end`, until `max_particles` were emitted. Emitted particles get fresh ids (after the
/// sampled ones, in emission order).
struct Emitter {
  enum class Shape { rectangle, circle } shape = Shape::circle;
  Vec3 center{};                 ///< centre of the opening, m
  Vec3 velocity{};               ///< m/s; its direction is the nozzle's normal (must not be 0)
  double width = 0;              ///< rectangle: extent along the nozzle's first in-plane axis, m
  double height = 0;             ///< rectangle: extent along its second in-plane axis, m
  double radius = 0;             ///< circle, m
  double start = 0;              ///< s
  double end = 0;                ///< s (> start)
  std::size_t max_particles = 0; ///< cap on what this emitter adds
};

/// The emitter's opening as a lattice at `spacing` (m): offsets (a, b) in m along the nozzle's
/// two in-plane axes, centred on its centre (a rectangle's (floor(w/dx)+1) x (floor(h/dx)+1)
/// points; a circle's points of that square lattice within the radius). A layer emits one
/// particle per point.
std::vector<std::array<double, 2>> nozzle_lattice(const Emitter& emitter, double spacing);

/// A probe (scene "probes"): a named measurement sampled at the scene's probe_rate into
/// OUT/probes.csv (docs/scene-format.md, "Probes").
struct ProbeSpec {
  enum class Type {
    /// Pressure at a point (Pa): the Shepard-normalised kernel average of the fluid pressures
    /// within a support radius, sum_j p_j V_j W(x - x_j) / sum_j V_j W(x - x_j) with the scene's
    /// density kernel, averaged over the steps since the previous sample (dt-weighted); 0 when no
    /// fluid particle is within a support radius.
    pressure,
    /// A vertical gauge at (x, z) of `at` (m above the container floor): the highest point of the
    /// line where the fluid's colour field sum_j V_j W falls to 1/2; 0 when it never reaches it.
    height,
    /// The largest coordinate (m, world) along `axis` of the fluid body: the largest cluster of
    /// particles linked at one support radius, so that spray is left out.
    front,
    /// The pressure the fluid exerts on a wall at a point on it (Pa): the normal force of the
    /// fluid on the boundary particles of that wall around the point, per unit area (the
    /// boundary pressure term's reaction, Akinci et al. 2012 eq. 10, weighted over the wall by a
    /// 2-D cubic spline of one support radius), averaged over the steps like `pressure`. The
    /// point must lie within half a spacing of a closed container face or a collider's surface.
    wall_pressure,
  };
  std::string name; ///< unique; the column's name in probes.csv
  Type type = Type::pressure;
  Vec3 at{};    ///< m, world (pressure: the point; height: x and z of the gauge)
  int axis = 0; ///< front: 0 x, 1 y, 2 z
};

/// The scene's name of a probe type ("pressure", "height", "front").
const char* probe_type_name(ProbeSpec::Type type);

/// Default probe_rate, Hz (or time.fps when that is higher): 1 kHz puts five samples on the
/// ~5 ms rise of the impact pressure in SPHERIC Test 2 (Kleefsman et al. 2005, sensor P1).
inline constexpr double kDefaultProbeRate = 1000.0;

/// Number of container faces (container.open indexes them as 2 axis + side).
inline constexpr int kFaceCount = 6;
/// JSON name of container face 2 axis + side ("x_min", "x_max", "y_min", ...; side 0 = min).
const char* face_name(int face);

/// A validated scene.
struct Scene {
  std::string name;                      ///< scene name (metadata, reports)
  std::string description;               ///< free text
  std::string source;                    ///< file the scene came from ("" when parsed from text)
  std::string hash;                      ///< hex FNV-1a 64 digest of the scene file's bytes
  Vec3 container_min{}, container_max{}; ///< container box, m
  /// container.open: faces without a wall, by index 2 axis + side. Fluid leaving through one is
  /// removed once it is a support radius beyond the box (counted in run.json).
  std::array<bool, kFaceCount> open_faces{};
  /// container.slip: faces whose wall gives no shear (wall_law leaves its boundary particles out),
  /// by index 2 axis + side: the symmetry planes of a slab standing for a 2-D flow.
  std::array<bool, kFaceCount> slip_faces{};
  std::vector<FluidBlock> fluid;
  std::vector<ColliderSpec> colliders; ///< mesh colliders (static solids), in scene order
  std::vector<Emitter> emitters;       ///< nozzles adding fluid during the run
  std::vector<ProbeSpec> probes;       ///< measurements written to OUT/probes.csv
  /// Samples per second of the probes, Hz (>= time.fps): sample k lands exactly at k / rate.
  double probe_rate = kDefaultProbeRate;
  double particle_spacing = 0.02; ///< lattice spacing, m
  Material material;
  Vec3 gravity{0.0, -9.81, 0.0}; ///< m/s^2
  EffectSet effects;
  TimeSettings time;
  SolverSettings solver;
  /// The "reconstruction" block as JSON text ("{}" when absent). Its keys belong to the
  /// reconstruction stage (tait::reconstruct::parse_meshing_settings reads and checks them), so
  /// the solver only checks that it is an object.
  std::string reconstruction = "{}";

  double support_radius() const { return solver.support_radius * particle_spacing; }
  /// True when face `side` (0 = min, 1 = max) of `axis` is open.
  bool face_open(int axis, int side) const { return open_faces[2 * axis + side]; }
  /// True when any container face is open.
  bool any_face_open() const {
    for (bool open : open_faces)
      if (open) return true;
    return false;
  }
  /// True when any container face is slip (container.slip).
  bool any_face_slip() const {
    for (bool slip : slip_faces)
      if (slip) return true;
    return false;
  }
};

/// Reads and validates a scene file. Throws tait::InputError "FILE: path.to.field: message".
Scene load_scene(const std::string& path);
/// Parses and validates scene text; `file` names it in error messages.
Scene parse_scene(const std::string& text, const std::string& file);

/// FNV-1a 64-bit digest of a byte string.
std::uint64_t fnv1a64(const std::string& bytes);
/// The same as 16 hex digits (the scene hash in cache metadata).
std::string fnv1a_hex(const std::string& bytes);

} // namespace tait::sim
