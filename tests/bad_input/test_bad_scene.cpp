// Bad scene files given to `tait simulate`: exit status 2, one line naming the file and the JSON
// path (or line and column), and the output folder (holding an earlier run) left untouched.
#include <chrono>
#include <regex>
#include <vector>

#include "bad_input_support.h"
#include "tait/atomic_file.h"

namespace tait {
namespace {

using test::expect_error;
using test::FolderSnapshot;
using test::q;

// A tiny valid scene (8 fluid particles, 3 frames); every case below breaks one thing in it.
const std::string kGoodScene = R"({
  "name": "bad_input_base",
  "container": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]},
  "particle_spacing": 0.04,
  "fluid": [{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}],
  "material": {"rest_density": 1000, "speed_of_sound": 10},
  "effects": ["gravity", "pressure", "walls"],
  "time": {"duration": 0.04, "fps": 50}
})";

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos)
    ADD_FAILURE() << "test scene lacks '" << from << "'";
  else
    text.replace(at, from.size(), to);
  return text;
}

struct SceneCase {
  std::string name;
  std::string text;
  std::vector<std::string> needles; // besides the file name
};

// Runs `tait simulate` on the scene text with an output folder that holds an earlier run's
// files; checks the error contract and that the folder is byte-for-byte and mtime unchanged.
void expect_scene_refused(const SceneCase& c) {
  test::ScratchDir dir("bad_scene_" + c.name);
  const std::string scene = dir.file(c.name + ".json");
  write_file_atomically(scene, c.text);
  const auto out = dir.path() / "out";
  std::filesystem::create_directories(out / "cache");
  write_file_atomically((out / "cache" / "frame_00000.vdb").string(), "an earlier run's frame");
  write_file_atomically((out / "cache" / "run.json").string(), "{\"earlier\": true}\n");
  const FolderSnapshot before = FolderSnapshot::of(out);

  const auto result =
      test::run_tait("simulate " + q(scene) + " -o " + q(out.string()), dir.path().string());
  std::cout << "[" << c.name << "] exit " << result.status << ": " << result.err;
  const test::CommandResult& r = result;
  expect_error(r, 2, {scene}, c.name);
  for (const std::string& needle : c.needles)
    EXPECT_NE(r.err.find(needle), std::string::npos)
        << c.name << ": message lacks '" << needle << "': " << r.err;
  const FolderSnapshot after = FolderSnapshot::of(out);
  EXPECT_TRUE(before == after) << c.name << ": output changed: " << before.listing() << "-> "
                               << after.listing();
}

TEST(BadScene, TheBaseSceneIsGood) {
  // Guards the cases below: each must fail for its own reason, not the base scene's.
  test::ScratchDir dir("bad_scene_base");
  const std::string scene = dir.file("good.json");
  write_file_atomically(scene, kGoodScene);
  const auto r = test::run_tait("simulate " + q(scene) + " -o " + q(dir.file("out")) + " --quiet",
                                dir.path().string());
  EXPECT_EQ(r.status, 0) << r.err;
}

TEST(BadScene, MalformedJsonGivesLineAndColumn) {
  // Missing comma: the parser stops at the token `"max"` on line 3, columns 32-36.
  const std::string text = "{\"name\": \"x\",\n  \"particle_spacing\": 0.04,\n"
                           "  \"container\": {\"min\": [0,0,0] \"max\": [1,1,1]}}";
  expect_scene_refused({"missing_comma", text, {"malformed JSON", "line 3, column "}});
  // The column points into the offending token.
  test::ScratchDir dir("bad_scene_column");
  const std::string scene = dir.file("s.json");
  write_file_atomically(scene, text);
  const auto r =
      test::run_tait("simulate " + q(scene) + " -o " + q(dir.file("out")), dir.path().string());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.err, m, std::regex("line 3, column (\\d+)"))) << r.err;
  const int column = std::stoi(m[1].str());
  EXPECT_GE(column, 32) << r.err;
  EXPECT_LE(column, 36) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("out"))) << "output folder created";

  expect_scene_refused({"truncated_json",
                        kGoodScene.substr(0, kGoodScene.size() / 2),
                        {"malformed JSON", "line 5, column", "unexpected end of input"}});
  expect_scene_refused({"empty_file", "", {"malformed JSON", "line 1, column 1"}});
  expect_scene_refused({"trailing_garbage", kGoodScene + "\n}", {"malformed JSON", "line 10"}});
}

TEST(BadScene, UnknownKeysSuggestTheNearestKnownOne) {
  expect_scene_refused(
      {"viscosty",
       replace(kGoodScene, "\"rest_density\": 1000", "\"rest_density\": 1000, \"viscosty\": 0.1"),
       {"material.viscosty", "unknown key", "did you mean \"viscosity\"?"}});
  expect_scene_refused({"particle_spacng",
                        replace(kGoodScene, "\"particle_spacing\"", "\"particle_spacng\""),
                        {"particle_spacng", "did you mean \"particle_spacing\"?"}});
  expect_scene_refused({"effect_typo",
                        replace(kGoodScene, "\"walls\"]", "\"wals\"]"),
                        {"effects[2]", "unknown effect \"wals\"", "did you mean \"walls\"?"}});
  // Far from every known key: no suggestion, but the list of known keys.
  const SceneCase far{"colour",
                      replace(kGoodScene, "\"name\"", "\"colour\": 3, \"name\""),
                      {"colour: unknown key; known keys: name, "}};
  expect_scene_refused(far);
}

TEST(BadScene, WrongTypesNameTheField) {
  expect_scene_refused({"spacing_string",
                        replace(kGoodScene, "0.04,", "\"0.04\","),
                        {"particle_spacing", "expected a number, got a string"}});
  expect_scene_refused({"fluid_object",
                        replace(kGoodScene,
                                "[{\"box\": {\"min\": [0, 0, 0], \"max\": [0.1, 0.1, "
                                "0.1]}}]",
                                "{\"box\": 1}"),
                        {"fluid", "expected an array of blocks, got an object"}});
  expect_scene_refused({"vector_of_two",
                        replace(kGoodScene, "\"max\": [0.2, 0.2, 0.2]", "\"max\": [0.2, 0.2]"),
                        {"container.max", "expected an array of 3 numbers"}});
  expect_scene_refused(
      {"component_null",
       replace(kGoodScene, "\"max\": [0.2, 0.2, 0.2]", "\"max\": [0.2, null, 0.2]"),
       {"container.max[1]", "expected a number, got null"}});
  expect_scene_refused({"effect_number",
                        replace(kGoodScene, "\"walls\"]", "5]"),
                        {"effects[2]", "expected an effect name, got a number"}});
  expect_scene_refused({"time_array",
                        replace(kGoodScene, "{\"duration\": 0.04, \"fps\": 50}", "[0.04, 50]"),
                        {"time", "expected an object, got an array"}});
}

TEST(BadScene, MissingRequiredFieldsAreNamed) {
  expect_scene_refused({"no_name",
                        replace(kGoodScene, "\"name\": \"bad_input_base\",", ""),
                        {"name: required key is missing"}});
  expect_scene_refused({"no_spacing",
                        replace(kGoodScene, "\"particle_spacing\": 0.04,", ""),
                        {"particle_spacing: required key is missing"}});
  expect_scene_refused({"no_container_max",
                        replace(kGoodScene, ", \"max\": [0.2, 0.2, 0.2]", ""),
                        {"container.max: required key is missing"}});
  expect_scene_refused(
      {"no_effects",
       replace(kGoodScene, "\"effects\": [\"gravity\", \"pressure\", \"walls\"],", ""),
       {"effects: required key is missing"}});
  expect_scene_refused(
      {"no_sphere_radius",
       replace(kGoodScene, "{\"box\": {\"min\": [0, 0, 0], \"max\": [0.1, 0.1, 0.1]}}",
               "{\"sphere\": {\"center\": [0.1, 0.1, 0.1]}}"),
       {"fluid[0].sphere.radius: required key is missing"}});
}

TEST(BadScene, ImpossibleValuesAreRefused) {
  expect_scene_refused(
      {"zero_spacing", replace(kGoodScene, "0.04,", "0,"), {"particle_spacing: must be positive"}});
  expect_scene_refused({"negative_spacing",
                        replace(kGoodScene, "0.04,", "-0.01,"),
                        {"particle_spacing: must be positive", "-0.01"}});
  expect_scene_refused({"negative_density",
                        replace(kGoodScene, "1000", "-1000"),
                        {"material.rest_density: must be positive", "-1000"}});
  expect_scene_refused({"zero_density",
                        replace(kGoodScene, "1000", "0"),
                        {"material.rest_density: must be positive"}});
  expect_scene_refused({"zero_fps",
                        replace(kGoodScene, "\"fps\": 50", "\"fps\": 0"),
                        {"time.fps: must be positive"}});
  expect_scene_refused({"negative_fps",
                        replace(kGoodScene, "\"fps\": 50", "\"fps\": -30"),
                        {"time.fps: must be positive"}});
  expect_scene_refused({"zero_duration",
                        replace(kGoodScene, "\"duration\": 0.04", "\"duration\": 0"),
                        {"time.duration: must be positive"}});
  expect_scene_refused({"absurd_frame_count",
                        replace(kGoodScene, "\"fps\": 50", "\"fps\": 1e300"),
                        {"time: duration * fps", "frames"}});
  expect_scene_refused({"box_outside",
                        replace(kGoodScene, "\"max\": [0.1, 0.1, 0.1]", "\"max\": [0.1, 0.3, 0.1]"),
                        {"fluid[0].box", "fluid outside the container", "[0.1, 0.3, 0.1]"}});
  expect_scene_refused(
      {"sphere_outside",
       replace(kGoodScene, "{\"box\": {\"min\": [0, 0, 0], \"max\": [0.1, 0.1, 0.1]}}",
               "{\"box\": {\"min\": [0, 0, 0], \"max\": [0.1, 0.1, 0.1]}}, {\"sphere\": "
               "{\"center\": [0.19, 0.1, 0.1], \"radius\": 0.05}}"),
       {"fluid[1].sphere", "fluid outside the container"}});
  expect_scene_refused({"inverted_box",
                        replace(kGoodScene, "\"min\": [0, 0, 0], \"max\": [0.1,",
                                "\"min\": [0.1, 0, 0], \"max\": [0.05,"),
                        {"fluid[0].box.max", "must exceed box.min"}});
  expect_scene_refused({"container_too_small",
                        replace(kGoodScene, "[0.2, 0.2, 0.2]", "[0.2, 0.05, 0.2]"),
                        {"container.max", "two particle spacings"}});
}

TEST(BadScene, MoreParticlesThanMemoryIsRefusedUpFront) {
  // 1e-3 m^3 of fluid at 1 um spacing: 1e15 particles, petabytes. Estimated from volume /
  // spacing^3 before anything is allocated, so it fails at once.
  const auto start = std::chrono::steady_clock::now();
  expect_scene_refused(
      {"petabytes",
       replace(kGoodScene, "0.04,", "1e-6,"),
       {"particle_spacing", "about 1e+15 particles", "needs about", " GB", "available"}});
  // 1e9 particles at 0.1 mm: ~200 GB, more than any test machine has, still refused at once.
  expect_scene_refused({"hundreds_of_gigabytes",
                        replace(kGoodScene, "0.04,", "0.0001,"),
                        {"particle_spacing", "needs about", " GB"}});
  // A huge walled container around a small fluid: the wall particles alone do not fit.
  expect_scene_refused(
      {"walls_too_big",
       replace(replace(kGoodScene, "[0.2, 0.2, 0.2]", "[1000, 1000, 1000]"), "0.04,", "0.001,"),
       {"particle_spacing", "the walls about", "needs about"}});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 10.0) << "the memory check must not allocate or sample first";
}

TEST(BadScene, MissingAndUnreadableSceneFiles) {
  test::ScratchDir dir("bad_scene_files");
  const std::string missing = dir.file("missing.json");
  auto r =
      test::run_tait("simulate " + q(missing) + " -o " + q(dir.file("out")), dir.path().string());
  expect_error(r, 2, {missing, "cannot open"}, "missing scene");
  // A folder given as the scene.
  r = test::run_tait("simulate " + q(dir.path().string()) + " -o " + q(dir.file("out")),
                     dir.path().string());
  expect_error(r, 2, {dir.path().string()}, "folder as scene");
  EXPECT_FALSE(std::filesystem::exists(dir.file("out")));
}

// KNOWN FAILURE (reported to the lead, not in a file this suite's author owns): a scene whose
// blocks hold no lattice point passes parse_scene; the solver refuses it (exit 2, one good
// line) but pipeline/stages.cpp has already created OUT/cache and written run.json
// ("failed": true) over an earlier run's. Fix: create the folder and write run.json only after
// on_start (the solver is constructed); an InputError before that writes nothing.
TEST(BadScene, FluidWithNoLatticePointLeavesNoOutput) {
  expect_scene_refused(
      {"no_lattice_point",
       replace(kGoodScene, "\"max\": [0.1, 0.1, 0.1]", "\"max\": [0.01, 0.01, 0.01]"),
       {"fluid", "no point of the particle lattice"}});
}

} // namespace
} // namespace tait
