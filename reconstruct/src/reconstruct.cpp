// reconstruct_surface (tait/reconstruct/reconstruct.h): the stage's phases in order, each in a
// file of its own: particles.h (local frame, volumes), anisotropy.h (Yu & Turk 2010 kernels),
// thin_features.h (the voxel that holds thin sheets and filaments), field.h (the sparse colour
// field), surface.h (c = 1/2 isosurface and clean-up), attributes.h (normals, velocities,
// world units, the field file).
#include "tait/reconstruct/reconstruct.h"

#include <cmath>
#include <sstream>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "anisotropy.h"
#include "attributes.h"
#include "field.h"
#include "particles.h"
#include "surface.h"
#include "tait/errors.h"
#include "tait/timing.h"
#include "thin_features.h"

namespace tait::reconstruct {
namespace {

/// The frame's kernels in the local voxel frame of p (refined for thin features); returns the
/// volumes' and the kernels' phase times through `result`.
detail::KernelSet make_kernels(const cache::ParticleFrame& frame, const ReconstructionSettings& s,
                               detail::Prepared& p, SurfaceResult& result) {
  const std::size_t n = frame.size();
  auto phase = Clock::now();
  const std::vector<float> volume = detail::particle_volumes(frame, s, p, result.warnings);
  result.seconds.neighbours = seconds_since(phase);
  phase = Clock::now();
  // Every array is filled below, each element written once (by set_isotropic or the
  // anisotropy), in parallel.
  detail::KernelSet kernels;
  kernels.centre.resize(n);
  kernels.metric.resize(n);
  kernels.amplitude.resize(n);
  kernels.extent.resize(n);
  const bool with_velocity = s.velocity && frame.velocity.size() == n;
  if (with_velocity) kernels.velocity.resize(n);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      kernels.centre[i] = p.local[i];
      if (with_velocity) kernels.velocity[i] = frame.velocity[i];
    }
  });
  for (std::size_t i = 0; with_velocity && i < n; ++i)
    for (float x : kernels.velocity[i])
      if (!std::isfinite(x))
        throw InputError("particle " + std::to_string(i) + " has a non-finite velocity");
  if (s.kernel == Kernel::iso) {
    const double radius_vox = effective_support_radius(s) * p.spacing / p.voxel;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i)
        detail::set_isotropic(kernels, i, radius_vox, volume[i]);
    });
  } else {
    const detail::AnisotropyResult aniso = detail::set_anisotropic(kernels, s, p, volume);
    result.anisotropic_particles = aniso.anisotropic;
    const detail::ThinFeatureReport thin = detail::measure_thin_features(kernels, aniso, p, s);
    result.thin_feature_particles = thin.particles;
    result.thinnest_band = thin.thinnest_band;
    result.refinement = thin.refinement;
    if (thin.limited) {
      std::ostringstream note;
      note << "thin features: the thinnest band (" << thin.thinnest_band
           << " spacings) needs a voxel finer than voxel_size / max_refinement ("
           << s.max_refinement << "); it may be cut";
      result.warnings.push_back(note.str());
    }
    detail::refine_voxels(kernels, p, thin.refinement);
  }
  result.seconds.anisotropy = seconds_since(phase);
  return kernels;
}

} // namespace

SurfaceResult reconstruct_surface(const cache::ParticleFrame& frame,
                                  const ReconstructionSettings& s) {
  const auto start = Clock::now();
  validate_settings(s);
  openvdb::initialize();
  frame.check_consistent("frame");
  SurfaceResult result;
  result.particles = frame.size();

  detail::Prepared p = detail::prepare(frame, s, effective_voxel_size(s));
  if (frame.size() == 0) {
    result.voxel_size = p.voxel;
    result.warnings.push_back("empty mesh: the frame has no particles");
    result.metrics = compute_metrics(result.mesh);
    result.seconds.total = seconds_since(start);
    return result;
  }
  const detail::KernelSet kernels = make_kernels(frame, s, p, result);
  result.voxel_size = p.voxel;

  auto phase = Clock::now();
  detail::Field field = detail::rasterise(kernels);
  result.active_voxels = field.active_voxels;
  result.seconds.field = seconds_since(phase);

  phase = Clock::now();
  result.mesh = detail::isosurface(field);
  result.seconds.mesh = seconds_since(phase);

  // Clean-up, positions still in local voxel units. The metrics the clean-up's check computed
  // are those of the final mesh unless something changed it afterwards (then computed again).
  phase = Clock::now();
  bool have_metrics = false;
  MeshMetrics metrics =
      detail::clean_up(result.mesh, s, p.voxel / p.spacing, have_metrics, result.warnings);
  result.seconds.cleanup = seconds_since(phase);

  phase = Clock::now();
  detail::set_vertex_attributes(result.mesh, field, p, !kernels.velocity.empty());
  result.seconds.attributes = seconds_since(phase);
  if (!s.field_path.empty()) detail::write_field_file(s.field_path, field, p);

  if (have_metrics) {
    // Area and volume are translation invariant (compute_metrics takes its origin at a vertex).
    metrics.area *= p.voxel * p.voxel;
    metrics.volume *= p.voxel * p.voxel * p.voxel;
    result.metrics = metrics;
  } else {
    result.metrics = compute_metrics(result.mesh);
  }
  if (result.mesh.triangles.empty())
    result.warnings.push_back("empty mesh: the colour field never reaches 1/2 (too few or too "
                              "sparse particles)");
  result.seconds.total = seconds_since(start);
  return result;
}

} // namespace tait::reconstruct
