// The tiny dam break the pipeline tests run end to end (tests/pipeline).
#pragma once

namespace tait::test {

// A small dam break: about 1,000 particles, 7 frames (0.3 s at 20 fps), seconds to run.
constexpr const char* kTinyScene = R"({
  "name": "tiny_dam_break",
  "description": "end-to-end test scene",
  "container": {"min": [0, 0, 0], "max": [0.4, 0.3, 0.2]},
  "particle_spacing": 0.02,
  "fluid": [{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}],
  "material": {"rest_density": 1000, "viscosity": 0.01, "density_error": 0.01, "exponent": 7},
  "gravity": [0, -9.81, 0],
  "effects": ["gravity", "pressure", "viscosity", "walls"],
  "time": {"duration": 0.3, "fps": 20, "cfl": 0.4},
  "reconstruction": {"kernel": "aniso", "voxel_size": 0.5, "format": "ply"}
})";
constexpr int kTinyFrames = 7;

} // namespace tait::test
