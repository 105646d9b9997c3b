// The reconstruction's settings: one string table per choice, and the one reader of the scene's
// "reconstruction" block (every key, unknown keys and bad values refused, naming the key).
#include <gtest/gtest.h>

#include "tait/errors.h"
#include "tait/reconstruct/settings.h"

namespace tait::reconstruct {
namespace {

template <typename Enum, typename Parse> void expect_round_trip(Parse parse) {
  for (const std::string& name : names(Enum{}))
    EXPECT_EQ(to_string(parse(name, "test")), name);
}

TEST(Settings, EveryChoiceHasOneStringTable) {
  expect_round_trip<Kernel>(parse_kernel);
  expect_round_trip<ParticleVolume>(parse_volume);
  expect_round_trip<MeshFormat>(parse_mesh_format);
  expect_round_trip<ThinFeatures>(parse_thin_features);
  try {
    parse_kernel("anso", "--kernel");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "--kernel: \"anso\" is not one of iso, aniso (did you mean \"aniso\"?)");
  }
}

TEST(Settings, AnEmptyBlockIsTheLibraryDefaults) {
  const MeshingSettings m = parse_meshing_settings("{}", "scene.json");
  const ReconstructionSettings d;
  EXPECT_EQ(m.surface.kernel, d.kernel);
  EXPECT_EQ(m.surface.voxel_size, d.voxel_size);
  EXPECT_EQ(m.surface.thin_features, d.thin_features);
  EXPECT_EQ(m.format, kDefaultMeshFormat);
}

TEST(Settings, EveryKeyOfTheBlockIsRead) {
  const MeshingSettings m = parse_meshing_settings(
      R"({"kernel": "iso", "voxel_size": 0.4, "support_radius": 2.5, "thin_features": "off",
          "thin_band_samples": 2, "max_refinement": 2, "format": "obj", "volume": "summation",
          "interior_support_radius": 1.5, "neighbourhood_radius": 4.5, "smoothing_radius": 5,
          "lambda": 0.5, "bias_correction": false, "smoothed_covariance": true, "k_r": 3,
          "k_s": 1200, "k_n": 0.6, "n_eps": 10, "cleanup": false, "smoothing_iterations": 2,
          "decimation_ratio": 0.5, "decimation_error": 0.1, "velocity": false})",
      "scene.json");
  const ReconstructionSettings& s = m.surface;
  EXPECT_EQ(s.kernel, Kernel::iso);
  EXPECT_EQ(s.voxel_size, 0.4);
  EXPECT_EQ(s.support_radius, 2.5);
  EXPECT_EQ(s.thin_features, ThinFeatures::off);
  EXPECT_EQ(s.thin_band_samples, 2.0);
  EXPECT_EQ(s.max_refinement, 2);
  EXPECT_EQ(m.format, MeshFormat::obj);
  EXPECT_EQ(s.volume, ParticleVolume::summation);
  EXPECT_EQ(s.interior_support_radius, 1.5);
  EXPECT_EQ(s.neighbourhood_radius, 4.5);
  EXPECT_EQ(s.smoothing_radius, 5.0);
  EXPECT_EQ(s.lambda, 0.5);
  EXPECT_FALSE(s.bias_correction);
  EXPECT_TRUE(s.smoothed_covariance);
  EXPECT_EQ(s.k_r, 3.0);
  EXPECT_EQ(s.k_s, 1200.0);
  EXPECT_EQ(s.k_n, 0.6);
  EXPECT_EQ(s.n_eps, 10);
  EXPECT_FALSE(s.cleanup);
  EXPECT_EQ(s.smoothing_iterations, 2);
  EXPECT_EQ(s.decimation_ratio, 0.5);
  EXPECT_EQ(s.decimation_error, 0.1);
  EXPECT_FALSE(s.velocity);
  EXPECT_EQ(meshing_setting_keys().size(), 23u); // every key above, none forgotten
}

void expect_error(const std::string& block, const std::string& message) {
  try {
    parse_meshing_settings(block, "scene.json");
    FAIL() << "no error for " << block;
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(Settings, BadBlocksNameTheKey) {
  expect_error(R"({"kernel": "isotropic"})",
               "scene.json: reconstruction.kernel: \"isotropic\" is not one of iso, aniso");
  expect_error(R"({"voxel_sise": 0.5})",
               "scene.json: reconstruction.voxel_sise: unknown key (did you mean "
               "\"voxel_size\"?); "
               "known keys: kernel, voxel_size, support_radius, thin_features, thin_band_samples, "
               "max_refinement, format, volume, interior_support_radius, neighbourhood_radius, "
               "smoothing_radius, lambda, bias_correction, smoothed_covariance, k_r, k_s, k_n, "
               "n_eps, cleanup, smoothing_iterations, decimation_ratio, decimation_error, "
               "velocity");
  expect_error(R"({"voxel_size": "fine"})",
               "scene.json: reconstruction.voxel_size: expected a number");
  expect_error(R"({"voxel_size": -1})", "scene.json: reconstruction.voxel_size: must be >= 0");
  expect_error(R"({"lambda": 2})", "scene.json: reconstruction.lambda: must be in [0, 1]");
  expect_error(R"({"n_eps": 2.5})", "scene.json: reconstruction.n_eps: expected an integer");
  expect_error(R"({"cleanup": 1})", "scene.json: reconstruction.cleanup: expected true or false");
  expect_error(R"({"format": "fbx"})",
               "scene.json: reconstruction.format: \"fbx\" is not one of ply, obj, glb, stl (did "
               "you mean \"obj\"?)");
  expect_error(R"([1])", "scene.json: reconstruction: expected an object");
  expect_error(R"({"max_refinement": 4294967298})",
               "scene.json: reconstruction.max_refinement: out of range");
  expect_error(R"({"voxel_size": 0.01})",
               "scene.json: reconstruction.voxel_size: must be at least support_radius / 64 (the "
               "kernel spans at most 64 voxels)");
}

TEST(Settings, ABlockStartsFromItsBase) {
  MeshingSettings base;
  base.surface.lambda = 0.3;
  const MeshingSettings m = parse_meshing_settings(R"({"kernel": "iso"})", "s.json", base);
  EXPECT_EQ(m.surface.lambda, 0.3);
  EXPECT_EQ(m.surface.kernel, Kernel::iso);
}

} // namespace
} // namespace tait::reconstruct
