// The reconstruction's settings: one set of defaults for every way in (the scene's
// "reconstruction" block, `tait run`, `tait reconstruct`, `tait compare`, `tait submit`), each
// choice an enum with one string table, and the one reader that fills them from JSON.
//
// Every length is relative to the particle spacing dx, so a scene scaled by any factor gives the
// same mesh scaled by that factor. The defaults are justified in docs/reconstruction.md (the
// study's thin-feature and voxel sweeps).
#pragma once

#include <string>
#include <vector>

namespace tait::reconstruct {

/// The colour field's kernel.
enum class Kernel {
  iso,  ///< radial poly6 kernel (Mueller et al. 2003)
  aniso ///< Yu & Turk (2010) ellipsoidal kernels from the neighbourhood's covariance
};

/// How a particle's volume m_j / rho_j is taken.
enum class ParticleVolume {
  rest,     ///< m / rho0: summation densities are deficient at a free surface and would inflate it
  summation ///< m / rho_j, the cached density
};

/// Mesh file formats. GLB is the default: Blender (and Houdini, three.js, the Khronos validator)
/// read its vertex normals, so the surface renders smooth with no fix-up, glTF is Y-up like
/// tait's world, and it is binary and compact. Blender 3.4 ignores PLY normals (renders faceted).
enum class MeshFormat { ply, obj, glb, stl };

/// Whether the voxel size is refined for thin sheets and filaments (see ReconstructionSettings).
enum class ThinFeatures {
  refine, ///< measure every thin feature's c >= 1/2 band and sample it finely enough to hold
  off     ///< the voxel size as given, whatever it cuts
};

/// The default output format (see MeshFormat).
inline constexpr MeshFormat kDefaultMeshFormat = MeshFormat::glb;

/// The names of a choice, in enum order ("iso", "aniso"; ...): the one string table of each.
const std::vector<std::string>& names(Kernel);
const std::vector<std::string>& names(ParticleVolume);
const std::vector<std::string>& names(MeshFormat);
const std::vector<std::string>& names(ThinFeatures);
std::string to_string(Kernel value);
std::string to_string(ParticleVolume value);
std::string to_string(MeshFormat value);
std::string to_string(ThinFeatures value);
/// Name -> value; throws tait::InputError "WHERE: \"x\" is not one of a, b (did you mean ...?)".
Kernel parse_kernel(const std::string& name, const std::string& where = "kernel");
ParticleVolume parse_volume(const std::string& name, const std::string& where = "volume");
MeshFormat parse_mesh_format(const std::string& name, const std::string& where = "--format");
ThinFeatures parse_thin_features(const std::string& name,
                                 const std::string& where = "thin_features");

/// How a frame is turned into a surface.
struct ReconstructionSettings {
  /// The kernel. Anisotropic by default: it keeps a flat surface flat and thin sheets whole (the
  /// point of the product); "iso" costs about half as much (docs/reconstruction.md).
  Kernel kernel = Kernel::aniso;
  /// Particle spacing dx, m; 0 takes the frame's metadata (particle_spacing). Must end up > 0.
  double particle_spacing = 0.0;
  /// Kernel support radius R, in spacings (W = 0 beyond R); 0 = the kernel's default: 2 for
  /// iso (the smallest support that gives a smooth field on a lattice, ~33 particles inside),
  /// 4 for aniso (a surface kernel flattened to ~0.3 R must still bridge the one-spacing gap
  /// to the next layer of particles).
  double support_radius = 0.0;
  /// Aniso only: support radius of particles deep inside (full neighbourhood, no pull), in
  /// spacings; their kernels never shape the surface, so a small one saves time. 0 = use
  /// support_radius for them too.
  double interior_support_radius = 2.0;
  /// Voxel edge of the colour-field grid, in spacings; 0 = the kernel's default: 1 for iso
  /// (half its support radius: the accuracy tests pass, and it meets the speed target), 0.75
  /// for aniso (its flattened surface kernels are ~1.2 spacings thick; at 1 the flat-top test
  /// fails). With thin_features = refine this is the coarsest voxel: a frame with thin sheets
  /// or filaments is sampled finer. The lattice is fixed in world space (voxel centres at
  /// integer multiples of the voxel size), so a still surface never flickers.
  double voxel_size = 0.0;
  /// Thin sheets and filaments (aniso only): with "refine" the frame's voxel is the largest
  /// voxel_size / m (m = 1, 2, ... up to max_refinement) that samples every thin feature's
  /// c >= 1/2 band at least thin_band_samples times across, so a sheet or filament the field
  /// holds together comes out as one piece at any tilt (docs/reconstruction.md, "Thin
  /// features").
  ThinFeatures thin_features = ThinFeatures::refine;
  /// Samples across the thinnest band, dimensionless: sqrt(3) is the least that guarantees the
  /// voxels inside a slab or a tube are face-connected whatever its orientation (a slab needs
  /// sqrt(2), a tube sqrt(3)), so marching cubes joins them into one surface.
  double thin_band_samples = 1.7320508075688772;
  /// Largest refinement factor m of the voxel size (cost grows as m^3); a thinner band than it
  /// can sample is reported as a warning.
  int max_refinement = 3;
  /// Particle volume (see ParticleVolume). Without mass or rest density in the frame the volume
  /// is dx^3.
  ParticleVolume volume = ParticleVolume::rest;

  // --- anisotropic kernel (Yu & Turk 2010, section 4) ---
  /// Neighbourhood radius r_i for the covariance (and the smoothing of particles away from a
  /// free surface), in spacings (the paper uses r_i = 2 h). 5: with 4 the covariance of a noisy
  /// surface is noisy enough to tilt the flattened kernels and roughen a flat surface.
  double neighbourhood_radius = 5.0;
  /// Radius of the in-layer smoothing of free-surface particles (bias_correction), in spacings;
  /// 0 = neighbourhood_radius. Wider than r_i because a layer is two-dimensional: it takes more
  /// of it to average the noise away.
  double smoothing_radius = 6.0;
  /// Laplacian smoothing of kernel centres, lambda (Yu & Turk eq. 6), dimensionless in [0, 1].
  double lambda = 0.9;
  /// Remove the free-surface bias of the smoothing (tait's addition; false = the paper's plain
  /// eq. 6). Near a free surface the neighbourhood is one-sided, so plain smoothing pulls a flat
  /// surface about one spacing inwards (the sphere test loses ~24% of its volume). With the
  /// correction a particle with a one-sided neighbourhood (mean offset > 0.25 spacing) weighs
  /// its neighbours also by exp(-(distance along that offset / 0.5 spacing)^2): it is averaged
  /// within its own layer, so noise is smoothed away but the layer stays where it is.
  bool bias_correction = true;
  /// Take the covariance (step 2) of the neighbours' smoothed centres rather than of their raw
  /// positions (tait's addition; false = the paper): kernels on a noisy flat surface then lie
  /// flat instead of tilting with the noise.
  bool smoothed_covariance = false;
  /// Largest ratio of covariance eigenvalues, k_r (eq. 10), dimensionless.
  double k_r = 4.0;
  /// Covariance scale k_s (eq. 10), in Yu & Turk's units: the covariance is first divided by
  /// 1400 times the covariance of a full rest-lattice neighbourhood, so the default makes an
  /// interior kernel exactly the isotropic one and any scene scale gives the same kernels.
  double k_s = 1400.0;
  /// Isotropic kernel scale for particles with few neighbours, k_n (eq. 10), dimensionless.
  double k_n = 0.5;
  /// Fewest neighbours (within r_i, self excluded) for an anisotropic kernel, N_eps. Yu & Turk
  /// use 25 (a statistically steady covariance); tait takes 4, because with the k_r clamp even a
  /// few neighbours give a bounded kernel, and a filament (a line of particles has 8-10
  /// neighbours within r_i) or a sheet's corner needs its elongated kernel: with an isotropic
  /// k_n kernel a line never reaches c = 1/2 and a corner makes specks.
  int n_eps = 4;

  // --- mesh ---
  /// Remove degenerate and duplicate faces and repair non-manifold spots (CGAL where needed).
  bool cleanup = true;
  /// Tangential smoothing iterations of the mesh (CGAL angle and area smoothing); 0 = off.
  int smoothing_iterations = 0;
  /// Decimation: keep this fraction of the triangles (CGAL edge collapse), in (0, 1]; 1 = off.
  double decimation_ratio = 1.0;
  /// Decimation error bound, in spacings: no collapse moves the surface farther than this
  /// (CGAL Bounded_distance_placement); 0 = off. With it alone, collapsing runs until the bound
  /// stops it.
  double decimation_error = 0.0;
  /// Interpolate particle velocity to the vertices (when the frame has velocities).
  bool velocity = true;
  /// When not empty, the colour field is also written to this .vdb file (FloatGrid "density").
  std::string field_path;
};

/// What a batch of frames is meshed with: the surface settings and the file format.
struct MeshingSettings {
  ReconstructionSettings surface;
  MeshFormat format = kDefaultMeshFormat;
};

/// The support radius and coarsest voxel size in use (the kernel defaults when 0), spacings.
double effective_support_radius(const ReconstructionSettings& settings);
double effective_voxel_size(const ReconstructionSettings& settings);

/// Throws tait::InputError unless the settings are valid (names the field at fault).
void validate_settings(const ReconstructionSettings& settings);

/// Fills settings from a JSON object's text (a scene's "reconstruction" block): every key of
/// ReconstructionSettings except particle_spacing and field_path, plus "format"; a key that is
/// absent keeps the value of `base`. Unknown keys, wrong types and bad values throw
/// tait::InputError "FILE: reconstruction.KEY: what" (with a did-you-mean).
MeshingSettings parse_meshing_settings(const std::string& json_object, const std::string& file,
                                       const MeshingSettings& base = {});

/// The keys parse_meshing_settings knows, in the order docs/scene-format.md lists them.
const std::vector<std::string>& meshing_setting_keys();

} // namespace tait::reconstruct
