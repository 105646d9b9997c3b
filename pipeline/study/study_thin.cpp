// The thin-feature sweep (reconstruction_thin.csv): a one-particle sheet (40 x 40 at 1 cm, the
// thinnest sheet SPH holds) at tilts 0, 10, 30, 45 degrees about z and a generic orientation,
// each at several offsets against the world-fixed voxel lattice, reconstructed with both
// kernels at a range of voxel sizes, with the thin-feature refinement on and off: how many
// pieces, whether closed and manifold, the area against twice the sheet's, the voxel actually
// used, and the time. It justifies the shipped aniso voxel and the refinement
// (docs/reconstruction.md, "Thin features").
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <tbb/task_arena.h>

#include "study.h"
#include "tait/cache/lattice.h"
#include "tait/reconstruct/reconstruct.h"
#include "tait/timing.h"

namespace tait::study {
namespace {

namespace fs = std::filesystem;
using reconstruct::Kernel;
using reconstruct::ReconstructionSettings;
using reconstruct::ThinFeatures;

constexpr const char* kSweepName = "reconstruction_thin";
constexpr double kDx = 0.01; ///< spacing, m
constexpr int kSide = 40;    ///< particles along the sheet's side
constexpr double kRho0 = 1000.0;
/// Voxel edges, spacings: the iso default (1) down to half a spacing.
constexpr double kVoxels[] = {1.0, 0.75, 0.6, 0.5};
constexpr double kVoxelsQuick[] = {0.75, 0.5};
/// Offsets of the sheet against the lattice, spacings (the aligned one first).
constexpr double kOffsets[][3] = {
    {0.0, 0.0, 0.0}, {0.13, 0.37, 0.21}, {0.5, 0.5, 0.5}, {0.71, 0.29, 0.83}};
/// Tilts about z, degrees; -1 is cache::tilt_rotation's generic orientation.
constexpr double kTilts[] = {0.0, 10.0, 30.0, 45.0, -1.0};

cache::ParticleFrame sheet(double degrees, const double offset[3]) {
  return cache::rotated_lattice(kDx, {kSide, 1, kSide}, degrees, {offset[0], offset[1], offset[2]},
                                kRho0);
}

std::string tilt_name(double degrees) {
  return degrees < 0.0 ? "generic" : cell(degrees);
}

} // namespace

std::string run_thin_feature_sweep(const StudySettings& settings) {
  CsvTable table;
  table.columns = {"kernel",     "thin_features", "voxel_size", "tilt",
                   "offset",     "components",    "closed",     "manifold",
                   "area_ratio", "refinement",    "voxel_used", "thinnest_band",
                   "seconds",    "particles",     "threads",    "shipped_default"};
  const std::string path =
      (fs::path(settings.out_dir) / (std::string(kSweepName) + ".csv")).string();
  std::vector<double> voxels;
  if (settings.quick)
    voxels.assign(std::begin(kVoxelsQuick), std::end(kVoxelsQuick));
  else
    voxels.assign(std::begin(kVoxels), std::end(kVoxels));
  const int offsets = settings.quick ? 2 : static_cast<int>(std::size(kOffsets));
  const int threads = tbb::this_task_arena::max_concurrency();
  const double sheet_area = 2.0 * kSide * kSide * kDx * kDx;
  const ReconstructionSettings shipped;
  for (double tilt : kTilts)
    for (int o = 0; o < offsets; ++o) {
      const cache::ParticleFrame frame = sheet(tilt, kOffsets[o]);
      for (double voxel : voxels)
        for (Kernel kernel : {Kernel::iso, Kernel::aniso})
          for (ThinFeatures thin : {ThinFeatures::refine, ThinFeatures::off}) {
            if (kernel == Kernel::iso && thin == ThinFeatures::refine) continue; // aniso only
            ReconstructionSettings s;
            s.kernel = kernel;
            s.voxel_size = voxel;
            s.thin_features = thin;
            const auto start = Clock::now();
            const reconstruct::SurfaceResult r = reconstruct::reconstruct_surface(frame, s);
            const double seconds = seconds_since(start);
            const auto& m = r.metrics;
            const bool is_default = kernel == shipped.kernel && thin == shipped.thin_features &&
                                    voxel == reconstruct::effective_voxel_size(shipped);
            char offset[64];
            std::snprintf(offset, sizeof offset, "%g %g %g", kOffsets[o][0], kOffsets[o][1],
                          kOffsets[o][2]);
            table.rows.push_back(
                {reconstruct::to_string(kernel), reconstruct::to_string(thin), cell(voxel),
                 tilt_name(tilt), offset, std::to_string(m.components), m.closed ? "yes" : "no",
                 m.manifold ? "yes" : "no", cell(m.area / sheet_area), std::to_string(r.refinement),
                 cell(r.voxel_size / kDx), cell(r.thinnest_band), cell(seconds),
                 std::to_string(frame.size()), std::to_string(threads),
                 is_default ? "default" : "none"});
            write_csv(path, table);
            if (settings.log) {
              char line[200];
              std::snprintf(line, sizeof line,
                            "thin sheet %s offset %d %s %s voxel %g: %zu pieces, area %.3f, "
                            "%.3f s",
                            tilt_name(tilt).c_str(), o, reconstruct::to_string(kernel).c_str(),
                            reconstruct::to_string(thin).c_str(), voxel, m.components,
                            m.area / sheet_area, seconds);
              settings.log(line);
            }
          }
    }
  return path;
}

} // namespace tait::study
