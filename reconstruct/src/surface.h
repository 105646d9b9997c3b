// The c = 1/2 isosurface of the colour field (openvdb::tools::volumeToMesh, outward triangles)
// and its clean-up (CGAL repair, optional smoothing and decimation), in local voxel units.
// Not a public header.
#pragma once

#include <string>
#include <vector>

#include "field.h"
#include "tait/reconstruct/mesh.h"
#include "tait/reconstruct/settings.h"

namespace tait::reconstruct::detail {

/// The isovalue: the lecture's surface c(x) = 1/2.
inline constexpr double kIsoValue = 0.5;

/// The c = 1/2 surface of the field, faces wound outwards (c falls outwards).
TriangleMesh isosurface(const Field& field);

/// Repairs, smooths and decimates as the settings say (voxel_spacings: the voxel in spacings,
/// for the decimation bound). Returns the metrics of the result in local voxel units when the
/// clean-up's own check computed them (nothing changed afterwards), else computes none and sets
/// `have_metrics` false. Warnings (repairs) are appended.
MeshMetrics clean_up(TriangleMesh& mesh, const ReconstructionSettings& settings,
                     double voxel_spacings, bool& have_metrics, std::vector<std::string>& warnings);

} // namespace tait::reconstruct::detail
