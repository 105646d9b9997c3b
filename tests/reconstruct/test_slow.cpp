// Slow cases (ctest -L slow): a larger sphere (radius 24 spacings) for both kernels, and a
// finer voxel size.
#include <gtest/gtest.h>

#include "support.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {
namespace {

TEST(ReconstructSlowSphere, Radius24BothKernels) {
  const double dx = 0.01;
  const std::array<double, 3> c{0.0031, -0.0017, 0.0023};
  const cache::ParticleFrame frame = test::lattice_sphere(dx, 24.0, c);
  for (const char* kernel : {"iso", "aniso"})
    for (double voxel : {0.5, 0.25}) {
      ReconstructionSettings s;
      s.kernel = parse_kernel(kernel);
      s.voxel_size = voxel;
      const SurfaceResult r = reconstruct_surface(frame, s);
      const double err = r.metrics.volume / (frame.size() * dx * dx * dx) - 1.0;
      const double rms =
          test::rms_radial_error(r.mesh, c, test::equivalent_radius(frame.size()) * dx) / dx;
      std::cout << "[sphere r=24 " << kernel << " voxel " << voxel << "] volume error " << err * 100
                << " % rms " << rms << " spacings, " << r.seconds.total << " s\n";
      EXPECT_LT(std::abs(err), 0.02);
      EXPECT_LT(rms, 0.15);
      EXPECT_TRUE(r.metrics.closed && r.metrics.manifold);
    }
}

} // namespace
} // namespace tait::reconstruct
