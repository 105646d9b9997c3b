// Scene validation: every bad input is an InputError "FILE: json.path: message".
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "tait/errors.h"
#include "tait/sim/scene.h"
#include "tait/sim/solver.h"
#include "test_helpers.h"

using namespace tait::sim;
using tait::sim::testing::scene_json;

namespace {

const std::string kBox = R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}])";
const std::string kEffects = R"(["gravity", "pressure", "viscosity", "walls"])";

// Parses `text` and returns the InputError message ("" if it parsed).
std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "scene.json");
  } catch (const tait::InputError& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Expects parsing `text` to fail with a message starting "scene.json: " and containing
// `fragment`.
void expect_error(const std::string& text, const std::string& fragment) {
  const std::string message = error_of(text);
  EXPECT_NE(message.find(fragment), std::string::npos)
      << "expected \"" << fragment << "\" in: \"" << message << "\"";
  EXPECT_EQ(message.rfind("scene.json: ", 0), 0u) << message;
}

} // namespace

TEST(Scene, ValidSceneParsesWithDefaults) {
  const Scene s = parse_scene(scene_json(kEffects, kBox), "scene.json");
  EXPECT_EQ(s.name, "test");
  EXPECT_EQ(s.fluid.size(), 1u);
  EXPECT_TRUE(s.effects.has(Effect::viscosity));
  EXPECT_FALSE(s.effects.has(Effect::artificial_viscosity));
  EXPECT_EQ(s.solver.kernel, KernelFamily::cubic_spline);
  EXPECT_EQ(s.solver.pressure_form, PressureForm::density_weighted);
  EXPECT_EQ(s.time.frame_count(), 31);
  EXPECT_EQ(s.reconstruction, "{}"); // no block: the reconstruction's own defaults
  EXPECT_EQ(s.hash.size(), 16u);
  // speed_of_sound 20 m/s -> k = rho0 c^2 / gamma
  EXPECT_NEAR(s.material.stiffness, 1000.0 * 400.0 / 7.0, 1e-9);
  EXPECT_EQ(s.material.stiffness_source, "speed_of_sound");
}

TEST(Scene, StiffnessFromEachSource) {
  const std::string k = scene_json(kEffects, kBox, R"({"min": [0,0,0], "max": [0.4,0.4,0.4]})",
                                   R"({"viscosity": 0.1, "stiffness": 500000})");
  const Scene a = parse_scene(k, "a.json");
  EXPECT_EQ(a.material.stiffness, 500000.0);
  EXPECT_NEAR(a.material.speed_of_sound, std::sqrt(7 * 500000.0 / 1000.0), 1e-9);
  // Becker & Teschner: c_s = v_max / sqrt(eta), k = rho0 c_s^2 / gamma
  const Scene b =
      parse_scene(scene_json(kEffects, kBox, R"({"min": [0,0,0], "max": [0.4,0.4,0.4]})",
                             R"({"viscosity": 0.1, "density_error": 0.01, "max_speed": 3})"),
                  "b.json");
  EXPECT_NEAR(b.material.speed_of_sound, 30.0, 1e-9);
  EXPECT_NEAR(b.material.stiffness, 1000.0 * 900.0 / 7.0, 1e-6);
  // density_error without max_speed: the dam-break front speed 2 sqrt(g H) of a 0.2 m column
  const Scene c =
      parse_scene(scene_json(kEffects, kBox, R"({"min": [0,0,0], "max": [0.4,0.4,0.4]})",
                             R"({"viscosity": 0.1, "density_error": 0.04})"),
                  "c.json");
  EXPECT_NEAR(c.material.speed_of_sound, 2 * std::sqrt(9.81 * 0.2) / 0.2, 1e-9);
  // A thrown block counts 3 times its speed (the sheets its impact spreads at a wall run at
  // 2.5-2.8x it): here 4 m/s, in a block whose top is 0.2 m above the floor.
  const Scene d =
      parse_scene(scene_json(kEffects, R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]},
                                "velocity": [0, -4, 0]}])",
                             R"({"min": [0,0,0], "max": [0.4,0.4,0.4]})",
                             R"({"viscosity": 0.1, "density_error": 0.01})"),
                  "d.json");
  EXPECT_NEAR(d.material.max_speed, 2 * std::sqrt(9.81 * 0.2) + 3 * 4.0, 1e-12);
  EXPECT_NEAR(d.material.speed_of_sound, d.material.max_speed / 0.1, 1e-9);
  expect_error(scene_json(kEffects, kBox, R"({"min": [0,0,0], "max": [0.4,0.4,0.4]})",
                          R"({"viscosity": 0.1, "stiffness": 5, "speed_of_sound": 3})"),
               "material: give at most one of");
}

TEST(Scene, UnknownKeysNameTheirPath) {
  const std::string good = scene_json(kEffects, kBox);
  expect_error(replace(good, R"("name": "test")", R"("name": "test", "colour": 1)"),
               "scene.json: colour: unknown key");
  expect_error(replace(good, R"("rest_density")", R"("rest_densty")"),
               "material.rest_densty: unknown key (did you mean \"rest_density\"?)");
  expect_error(replace(good, R"("max": [0.2, 0.2, 0.2])", R"("max": [0.2, 0.2, 0.2], "x": 1)"),
               "fluid[0].box.x: unknown key");
  expect_error(replace(good, R"("fps": 30)", R"("fps": 30, "substeps": 3)"),
               "time.substeps: unknown key");
  expect_error(replace(good, R"("walls"])", R"("walls", "surface_tensoin"])"),
               "effects[4]: unknown effect \"surface_tensoin\"");
}

TEST(Scene, WrongTypes) {
  const std::string good = scene_json(kEffects, kBox);
  expect_error(replace(good, R"("particle_spacing": 0.02)", R"("particle_spacing": "0.02")"),
               "particle_spacing: expected a number, got a string");
  expect_error(replace(good, R"("max": [0.4, 0.4, 0.4])", R"("max": [0.4, 0.4])"),
               "container.max: expected an array of 3 numbers");
  expect_error(replace(good, R"("rest_density": 1000)", R"("rest_density": true)"),
               "material.rest_density: expected a number, got a boolean");
  expect_error(replace(good, R"("effects": [)", R"("effects": [3, )"),
               "effects[0]: expected an effect name");
  expect_error(replace(good, kBox, R"({"box": 1})"), "fluid: expected an array of blocks");
}

TEST(Scene, ImpossibleValues) {
  const std::string good = scene_json(kEffects, kBox);
  expect_error(replace(good, R"("particle_spacing": 0.02)", R"("particle_spacing": 0)"),
               "particle_spacing: must be positive");
  expect_error(replace(good, R"("rest_density": 1000)", R"("rest_density": -1000)"),
               "material.rest_density: must be positive");
  expect_error(replace(good, R"("fps": 30)", R"("fps": 0)"), "time.fps: must be positive");
  expect_error(replace(good, R"("viscosity": 0.05)", R"("viscosity": 0)"),
               "material.viscosity: the effect \"viscosity\" is listed");
  expect_error(replace(good, R"("speed_of_sound": 20)", R"("speed_of_sound": -2)"),
               "material.speed_of_sound: must be positive");
  expect_error(replace(good, R"("walls"])", R"("walls", "walls"])"),
               "effects[4]: \"walls\" is listed twice");
  expect_error(replace(good, R"("particle_spacing": 0.02)", R"("particle_spacing": 0.00001)"),
               "particle_spacing: the fluid blocks would hold about");
}

TEST(Scene, FluidOutsideTheContainer) {
  expect_error(scene_json(kEffects, R"([{"box": {"min": [0, 0, 0], "max": [0.5, 0.2, 0.2]}}])"),
               "fluid[0].box: fluid outside the container");
  expect_error(
      scene_json(kEffects, kBox.substr(0, kBox.size() - 1) +
                               R"(, {"sphere": {"center": [0.3, 0.3, 0.3], "radius": 0.2}}])"),
      "fluid[1].sphere: fluid outside the container");
  expect_error(scene_json(kEffects, R"([{"box": {"min": [0.1, 0, 0], "max": [0.1, 0.2, 0.2]}}])"),
               "fluid[0].box.max: must exceed box.min");
  expect_error(scene_json(kEffects, "[]"), "fluid: must list at least one block");
}

TEST(Scene, MalformedJsonNamesLineAndColumn) {
  const std::string message = error_of("{\n  \"name\": \"x\",\n  \"particle_spacing\": ,\n}");
  EXPECT_NE(message.find("scene.json: malformed JSON at line 3"), std::string::npos) << message;
}

// The block's keys belong to the reconstruction (tests/reconstruct/test_settings.cpp); the
// scene keeps the block whole and refuses anything but an object.
TEST(Scene, ReconstructionBlockIsKeptForTheReconstruction) {
  const std::string good = scene_json(kEffects, kBox);
  const std::string with = replace(
      good, R"("name": "test")",
      R"("name": "test", "reconstruction": {"kernel": "iso", "voxel_size": 0.4, "format": "obj"})");
  const Scene s = parse_scene(with, "scene.json");
  const auto block = nlohmann::json::parse(s.reconstruction);
  EXPECT_EQ(block.at("kernel"), "iso");
  EXPECT_EQ(block.at("voxel_size"), 0.4);
  EXPECT_EQ(block.at("format"), "obj");
  expect_error(replace(good, R"("name": "test")", R"("name": "test", "reconstruction": "iso")"),
               "reconstruction: expected an object, got a string");
}

TEST(Scene, OpenFacesAreNamedAndValidated) {
  const std::string container = R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4], "open": [FACES]})";
  auto with = [&](const std::string& faces) {
    return scene_json(kEffects, kBox, replace(container, "FACES", faces));
  };
  const Scene s = parse_scene(with(R"("x_max", "y_min")"), "scene.json");
  EXPECT_TRUE(s.face_open(0, 1));
  EXPECT_TRUE(s.face_open(1, 0));
  EXPECT_FALSE(s.face_open(0, 0));
  EXPECT_FALSE(s.face_open(1, 1));
  EXPECT_TRUE(s.any_face_open());
  EXPECT_FALSE(parse_scene(with(""), "scene.json").any_face_open());
  expect_error(with(R"("x_mx")"),
               "container.open[0]: unknown face \"x_mx\" (did you mean \"x_max\"?)");
  expect_error(with(R"("z_min", "z_min")"), "container.open[1]: \"z_min\" is listed twice");
  expect_error(with("3"), "container.open[0]: expected a face name, got a number");
  expect_error(
      scene_json(kEffects, kBox, R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4], "open": "top"})"),
      "container.open: expected an array of face names, got a string");
}

TEST(Scene, WallFrictionNeedsItsEffectTheWallsAndACoefficient) {
  const std::string box = R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])";
  const std::string with_friction =
      R"({"rest_density": 1000, "speed_of_sound": 10, "wall_friction": 0.5})";
  const Scene s =
      parse_scene(scene_json(R"(["gravity", "pressure", "walls", "wall_friction"])", box,
                             R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", with_friction),
                  "scene.json");
  EXPECT_TRUE(s.effects.has(Effect::wall_friction));
  EXPECT_EQ(s.material.wall_friction, 0.5);
  expect_error(scene_json(R"(["gravity", "pressure", "wall_friction"])", box,
                          R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", with_friction),
               "effects: \"wall_friction\" couples the fluid to the walls: list \"walls\" too");
  expect_error(scene_json(R"(["gravity", "pressure", "walls"])", box,
                          R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", with_friction),
               "material.wall_friction: is set but the effect \"wall_friction\" is not listed");
  expect_error(scene_json(R"(["gravity", "pressure", "walls", "wall_friction"])", box,
                          R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                          R"({"rest_density": 1000, "speed_of_sound": 10})"),
               "material.wall_friction: the effect \"wall_friction\" is listed");
}

TEST(Scene, SurfaceTensionNeedsItsEffectPressureAModelAndACoefficient) {
  const std::string box = R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])";
  const std::string container = R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})";
  auto material = [](const std::string& surface) {
    return R"({"rest_density": 1000, "speed_of_sound": 10)" + surface + "}";
  };
  const std::string akinci = R"(, "surface_tension": {"model": "akinci", "coefficient": 0.5})";
  const Scene s = parse_scene(
      scene_json(R"(["pressure", "surface_tension"])", box, container, material(akinci)),
      "scene.json");
  EXPECT_TRUE(s.effects.has(Effect::surface_tension));
  EXPECT_EQ(s.material.surface_tension_model, SurfaceTensionModel::akinci);
  EXPECT_EQ(s.material.surface_tension, 0.5);
  const Scene bt = parse_scene(
      scene_json(
          R"(["pressure", "surface_tension"])", box, container,
          material(R"(, "surface_tension": {"model": "becker_teschner", "coefficient": 1e-3})")),
      "scene.json");
  EXPECT_EQ(bt.material.surface_tension_model, SurfaceTensionModel::becker_teschner);
  expect_error(
      scene_json(R"(["gravity", "surface_tension"])", box, container, material(akinci)),
      "effects: \"surface_tension\" acts on a pressure-bound fluid: list \"pressure\" too");
  expect_error(scene_json(R"(["pressure"])", box, container, material(akinci)),
               "material.surface_tension: is set but the effect \"surface_tension\" is not listed");
  expect_error(scene_json(R"(["pressure", "surface_tension"])", box, container, material("")),
               "material.surface_tension");
  expect_error(scene_json(R"(["pressure", "surface_tension"])", box, container,
                          material(R"(, "surface_tension": {"model": "akinci"})")),
               "material.surface_tension: give exactly one of \"coefficient\"");
  expect_error(scene_json(R"(["pressure", "surface_tension"])", box, container,
                          material(R"(, "surface_tension": {"coefficient": 1, "sigma": 0.07})")),
               "material.surface_tension: give exactly one of \"coefficient\"");
  expect_error(scene_json(R"(["pressure", "surface_tension"])", box, container,
                          material(R"(, "surface_tension": {"sigma": -0.07})")),
               "material.surface_tension.sigma: must be positive");
  const Scene by_sigma =
      parse_scene(scene_json(R"(["pressure", "surface_tension"])", box, container,
                             material(R"(, "surface_tension": {"sigma": 0.072})")),
                  "scene.json");
  EXPECT_EQ(by_sigma.material.surface_tension_target_sigma, 0.072);
  EXPECT_EQ(by_sigma.material.surface_tension, 0.0);
  expect_error(scene_json(R"(["pressure", "surface_tension"])", box, container,
                          material(R"(, "surface_tension": {"model": "becker_teschner",
                                      "sigma": 0.07})")),
               "material.surface_tension.sigma: only the akinci model is calibrated");
  expect_error(
      scene_json(R"(["pressure", "surface_tension"])", box, container,
                 material(R"(, "surface_tension": {"model": "akinci", "coefficient": 0})")),
      "material.surface_tension.coefficient: must be positive");
  expect_error(scene_json(R"(["pressure", "surface_tension"])", box, container,
                          material(R"(, "surface_tension": {"model": "beker", "coefficient": 1})")),
               "material.surface_tension.model: \"beker\" is not one of");
  expect_error(scene_json(R"(["pressure", "surface_tension"])", box, container,
                          material(R"(, "surface_tension": {"model": "akinci", "coefficient": 1,
                                      "angle": 90})")),
               "material.surface_tension.angle");
}

TEST(Scene, EmittersAreValidated) {
  const std::string box = R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])";
  auto with = [&](const std::string& emitter) {
    return scene_json(kEffects, box, R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                      R"({"rest_density": 1000, "viscosity": 0.01, "speed_of_sound": 10})",
                      R"(, "emitters": [)" + emitter + "]");
  };
  const Scene s = parse_scene(with(R"({"shape": "rectangle", "center": [0.2, 0.3, 0.2],
      "width": 0.1, "height": 0.06, "velocity": [0, -1, 0], "start": 0.1, "end": 0.5})"),
                              "scene.json");
  ASSERT_EQ(s.emitters.size(), 1u);
  EXPECT_EQ(s.emitters[0].width, 0.1);
  // Default cap: the nozzle's 6 x 4 lattice (0.1 x 0.06 m at 0.02 m) per layer, one layer per
  // spacing over 0.4 s at 1 m/s, plus the one at the start.
  EXPECT_EQ(nozzle_lattice(s.emitters[0], 0.02).size(), 24u);
  EXPECT_EQ(s.emitters[0].max_particles, std::size_t(24 * (20 + 1)));
  expect_error(with(R"({"shape": "square", "center": [0.2, 0.2, 0.2], "width": 0.1,
      "height": 0.1, "velocity": [1, 0, 0], "end": 1})"),
               "emitters[0].shape: \"square\" is not one of circle, rectangle");
  expect_error(with(R"({"shape": "circle", "center": [0.2, 0.2, 0.2], "radius": 0.05,
      "velocity": [0, 0, 0], "end": 1})"),
               "emitters[0].velocity: must not be zero");
  expect_error(with(R"({"shape": "circle", "center": [0.38, 0.2, 0.2], "radius": 0.05,
      "velocity": [1, 0, 0], "end": 1})"),
               "emitters[0].center: the nozzle");
  expect_error(with(R"({"shape": "circle", "center": [0.2, 0.2, 0.2], "radius": 0.05,
      "velocity": [1, 0, 0], "start": 1, "end": 1})"),
               "emitters[0].end: must be after start");
  expect_error(with(R"({"shape": "circle", "center": [0.2, 0.2, 0.2], "radius": 0.05,
      "width": 0.1, "velocity": [1, 0, 0], "end": 1})"),
               "emitters[0]: a circle takes \"radius\"");
  expect_error(with(R"({"shape": "circle", "center": [0.2, 0.2, 0.2], "radius": 0.05,
      "velocity": [1, 0, 0], "end": 1, "max_particles": 2.5})"),
               "emitters[0].max_particles: must be a whole number");
}

TEST(Scene, ShippedScenesAreValid) {
  const std::filesystem::path dir = std::filesystem::path(TAIT_SOURCE_DIR) / "data" / "scenes";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    SCOPED_TRACE(entry.path().string());
    const Scene s = load_scene(entry.path().string());
    EXPECT_EQ(s.name, entry.path().stem().string());
    ++count;
  }
  EXPECT_GE(count, 6);
}

TEST(Scene, MissingFileIsAnInputError) {
  EXPECT_THROW(load_scene("/nonexistent/scene.json"), tait::InputError);
}

TEST(Scene, FluidWithoutLatticePointsIsAnInputErrorAtStart) {
  // A block thinner than the wall gap holds no lattice point: refused before any step runs.
  const Scene s =
      parse_scene(scene_json(kEffects, R"([{"box": {"min": [0, 0, 0], "max": [0.01, 0.2, 0.2]}}])"),
                  "scene.json");
  EXPECT_THROW(tait::sim::Solver solver(s), tait::InputError);
}
