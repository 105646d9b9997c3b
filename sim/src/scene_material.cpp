// The scene's physics: which effects run (the names and requirements of kEffectTable) and the
// material (density, viscosities, surface tension, and the Tait stiffness from whichever of
// stiffness, speed_of_sound and density_error the scene gives).
#include "scene_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "tait/errors.h"
#include "tait/numbers.h"

namespace tait::sim::scene_parse {

void parse_effects(const ObjectReader& top, Scene& s, const std::string& file) {
  const json& effects = top.at("effects");
  require(effects.is_array(), file, "effects",
          "expected an array of effect names, got " + type_name(effects));
  std::vector<std::string> known;
  for (Effect e : all_effects())
    known.emplace_back(effect_name(e));
  for (std::size_t i = 0; i < effects.size(); ++i) {
    const std::string path = "effects[" + std::to_string(i) + "]";
    require(effects[i].is_string(), file, path,
            "expected an effect name, got " + type_name(effects[i]));
    const std::string name = effects[i].get<std::string>();
    bool found = false;
    for (Effect e : all_effects()) {
      if (name == effect_name(e)) {
        require(!s.effects.has(e), file, path, "\"" + name + "\" is listed twice");
        s.effects.add(e);
        found = true;
      }
    }
    require(found, file, path,
            "unknown effect \"" + name + "\"" + did_you_mean(name, known) +
                "; known effects: " + join(known));
  }
  // Requirements (kEffectTable's needs): "X <reason>: list "Y" too".
  for (const EffectInfo& row : kEffectTable) {
    if (!s.effects.has(row.effect)) continue;
    for (const EffectInfo& needed : kEffectTable)
      if ((row.needs & effect_bit(needed.effect)) && !s.effects.has(needed.effect))
        fail(file, "effects",
             "\"" + std::string(row.name) + "\" " + row.needs_reason + ": list \"" + needed.name +
                 "\" too");
  }
}

namespace {

void parse_surface_tension(const ObjectReader& m, Scene& s, const std::string& file) {
  Material& mat = s.material;
  if (s.effects.has(Effect::surface_tension)) {
    const ObjectReader st = m.object("surface_tension", {"model", "coefficient", "sigma"});
    mat.surface_tension_model =
        st.string("model", "akinci", false, {"akinci", "becker_teschner"}) == "akinci"
            ? SurfaceTensionModel::akinci
            : SurfaceTensionModel::becker_teschner;
    require(st.has("coefficient") != st.has("sigma"), file, "material.surface_tension",
            "give exactly one of \"coefficient\" (the model's) and \"sigma\" (N/m)");
    if (st.has("coefficient")) {
      mat.surface_tension = st.number("coefficient", 0.0, true);
      require(mat.surface_tension > 0, file, "material.surface_tension.coefficient",
              "must be positive");
    } else {
      require(mat.surface_tension_model == SurfaceTensionModel::akinci, file,
              "material.surface_tension.sigma",
              "only the akinci model is calibrated against sigma: give becker_teschner's "
              "\"coefficient\" (m^3/s^2)");
      mat.surface_tension_target_sigma = st.number("sigma", 0.0, true);
      require(mat.surface_tension_target_sigma > 0, file, "material.surface_tension.sigma",
              "must be positive (N/m; water is 0.072)");
    }
  } else {
    require(!m.has("surface_tension"), file, "material.surface_tension",
            "is set but the effect \"surface_tension\" is not listed");
  }
}

void parse_wall_friction(const ObjectReader& m, Scene& s, const std::string& file) {
  Material& mat = s.material;
  mat.wall_friction = m.number("wall_friction", 0.0);
  require(mat.wall_friction >= 0, file, "material.wall_friction", "must not be negative (Pa s)");
  if (s.effects.has(Effect::wall_friction)) {
    require(mat.wall_friction > 0, file, "material.wall_friction",
            "the effect \"wall_friction\" is listed, so the coefficient must be positive (Pa s)");
  } else {
    require(mat.wall_friction == 0, file, "material.wall_friction",
            "is set but the effect \"wall_friction\" is not listed");
  }
  // The law of the wall's Reynolds number is u y / nu: it needs the fluid's viscosity.
  if (s.effects.has(Effect::wall_law))
    require(mat.viscosity > 0, file, "material.viscosity",
            "the effect \"wall_law\" is listed, so the viscosity must be positive (Pa s; the law "
            "of the wall's sublayer is mu u / y)");
  // Slip faces say which walls give the law of the wall no shear: without it they mean nothing.
  if (s.any_face_slip())
    require(s.effects.has(Effect::wall_law), file, "container.slip",
            "names faces without wall shear, but the effect \"wall_law\" is not listed (slip "
            "faces are the law of the wall's; \"wall_friction\" acts on every wall)");
}

// How much faster than a thrown block the fastest flow its impact makes is: the sheet a block
// spreads where it meets a wall runs at 2.5-2.8 times the block's speed (measured: the study's
// impacts sweep, docs/accuracy.md), and that sheet's own impact into the next wall is what
// compresses a WCSPH fluid most. The compression of an impact is acoustic, about v / c_s (the
// water hammer), not the (v / c_s)^2 of steady flow that density_error's rule assumes, so c_s
// must be set by the sheet's speed: measured at eta = 1%, a block thrown into a corner at 30 m/s
// peaks at 30.8% compression with its initial speed counted once (c_s = 334 m/s) and at 12.8%
// with it counted 3 times (c_s = 934 m/s, 2.4x the steps), a block thrown into a wall at 20 m/s
// at 15.2%.
constexpr double kThrownBlockSheetFactor = 3.0;

// The expected largest speed of a scene, m/s: the dam-break front speed of shallow-water theory,
// 2 sqrt(g H) (Ritter 1892), for the height H of the highest fluid point (or nozzle) above the
// container floor, plus kThrownBlockSheetFactor times the largest initial speed of a block (or
// the nozzle speed, whichever is larger). 2 sqrt(g H) is sqrt(2) times the free-fall speed
// sqrt(2 g H), which this estimate used before and which real flows exceed by 2-2.5x at fronts
// and splashes (measured: 5.0 m/s in a 0.3 m dam break, free fall 2.4 m/s), so that a scene's
// density_error was overshot about 4-fold locally (33% peak compression at eta = 5%). A nozzle's
// stream is not thrown at a wall as a block: its speed counts once (not measured otherwise).
double expected_max_speed(const Scene& s) {
  double top_y = s.container_min[1], block_speed = 0, nozzle_speed = 0;
  auto speed = [](const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
  for (const FluidBlock& b : s.fluid) {
    top_y = std::max(top_y, b.shape == FluidBlock::Shape::box ? b.max[1] : b.center[1] + b.radius);
    block_speed = std::max(block_speed, speed(b.velocity));
  }
  // Emitted fluid: its nozzle height counts as a block's.
  for (const Emitter& em : s.emitters) {
    top_y = std::max(top_y, em.center[1]);
    nozzle_speed = std::max(nozzle_speed, speed(em.velocity));
  }
  return 2 * std::sqrt(speed(s.gravity) * (top_y - s.container_min[1])) +
         std::max(kThrownBlockSheetFactor * block_speed, nozzle_speed);
}

// WCSPH's equation of state: the Tait stiffness from whichever of stiffness, speed_of_sound and
// density_error the scene gives (density_error by default).
void parse_stiffness(const ObjectReader& m, Scene& s, const std::string& file) {
  Material& mat = s.material;
  const int given =
      int(m.has("stiffness")) + int(m.has("speed_of_sound")) + int(m.has("density_error"));
  require(given <= 1, file, "material",
          "give at most one of stiffness, speed_of_sound and density_error");
  const double gamma = mat.exponent, rho0 = mat.rest_density;
  if (m.has("stiffness")) {
    mat.stiffness = m.number("stiffness", 0.0);
    require(mat.stiffness > 0, file, "material.stiffness", "must be positive (Pa)");
    mat.stiffness_source = "stiffness";
  } else if (m.has("speed_of_sound")) {
    mat.speed_of_sound = m.number("speed_of_sound", 0.0);
    require(mat.speed_of_sound > 0, file, "material.speed_of_sound", "must be positive (m/s)");
    mat.stiffness = rho0 * mat.speed_of_sound * mat.speed_of_sound / gamma;
    mat.stiffness_source = "speed_of_sound";
  } else {
    const double eta = m.number("density_error", kDefaultDensityError);
    require(eta > 0 && eta < 1, file, "material.density_error",
            "must lie in (0, 1) (a fraction, 0.01 = 1%)");
    require(mat.max_speed > 0, file, "material.max_speed",
            "must be positive (m/s); the scene has no gravity or motion to estimate it from");
    // Becker & Teschner 2007, sec. 4: c_s = v_max / sqrt(eta), k = rho0 c_s^2 / gamma.
    mat.speed_of_sound = mat.max_speed / std::sqrt(eta);
    mat.stiffness = rho0 * mat.speed_of_sound * mat.speed_of_sound / gamma;
    mat.stiffness_source = "density_error";
  }
  if (!m.has("density_error"))
    require(!m.has("max_speed"), file, "material.max_speed", "is used only with density_error");
  // Speed of sound of the Tait equation: c_s^2 = dp/drho at rho0 = gamma k / rho0.
  mat.speed_of_sound = std::sqrt(gamma * mat.stiffness / rho0);
}

// DFSPH has no equation of state: its keys are refused, naming the one given.
void refuse_equation_of_state(const ObjectReader& m, const std::string& file) {
  for (const char* key :
       {"stiffness", "speed_of_sound", "density_error", "exponent", "negative_pressure"})
    require(!m.has(key), file, std::string("material.") + key,
            "belongs to WCSPH's equation of state; solver.pressure_solver is \"dfsph\", whose "
            "accuracy is solver.density_tolerance");
}

} // namespace

void parse_material(const ObjectReader& top, Scene& s, const std::string& file) {
  const ObjectReader m =
      top.object("material", {"rest_density", "viscosity", "exponent", "stiffness",
                              "speed_of_sound", "density_error", "max_speed", "negative_pressure",
                              "artificial_viscosity", "wall_friction", "surface_tension"});
  Material& mat = s.material;
  mat.rest_density = m.number("rest_density", mat.rest_density);
  require(mat.rest_density > 0, file, "material.rest_density",
          "must be positive (kg/m^3), got " + format_number(mat.rest_density));
  mat.viscosity = m.number("viscosity", 0.0);
  require(mat.viscosity >= 0, file, "material.viscosity", "must not be negative (Pa s)");
  if (s.effects.has(Effect::viscosity))
    require(mat.viscosity > 0, file, "material.viscosity",
            "the effect \"viscosity\" is listed, so the viscosity must be positive (Pa s)");
  mat.exponent = m.number("exponent", mat.exponent);
  require(mat.exponent >= 1, file, "material.exponent", "must be at least 1 (Tait gamma)");
  mat.clamp_negative_pressure =
      m.string("negative_pressure", "clamp", false, {"clamp", "keep"}) == "clamp";
  mat.artificial_viscosity = m.number("artificial_viscosity", 0.0);
  require(mat.artificial_viscosity >= 0, file, "material.artificial_viscosity",
          "must not be negative");
  if (s.effects.has(Effect::artificial_viscosity))
    require(mat.artificial_viscosity > 0, file, "material.artificial_viscosity",
            "the effect \"artificial_viscosity\" is listed, so alpha must be positive");
  parse_surface_tension(m, s, file);
  parse_wall_friction(m, s, file);
  mat.max_speed = m.number("max_speed", expected_max_speed(s));
  require(!m.has("max_speed") || mat.max_speed > 0, file, "material.max_speed",
          "must be positive (m/s)");
  if (s.solver.pressure_solver == PressureSolverKind::dfsph)
    refuse_equation_of_state(m, file);
  else
    parse_stiffness(m, s, file);
}

} // namespace tait::sim::scene_parse
