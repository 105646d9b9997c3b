// Pictures people can look at: a small software rasteriser that draws triangle meshes side by
// side from one camera, lit and labelled, and writes PNG. Used by `tait compare` (and the study).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tait::cli {

/// A triangle mesh to draw: positions in metres, optional per-vertex normals.
struct PreviewMesh {
  std::string label;                          ///< drawn above the panel
  std::vector<std::array<float, 3>> vertices; ///< m
  std::vector<std::array<float, 3>> normals;  ///< unit; empty = flat shading from faces
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

/// How the panels are drawn.
struct PreviewSettings {
  int panel_width = 480;  ///< px
  int panel_height = 400; ///< px
  /// Camera direction: azimuth around +y and elevation above the horizon, degrees. A three-quarter
  /// view from above shows both the free surface and the side walls of a splash.
  double azimuth = 35.0;
  double elevation = 30.0;
  /// Fraction of the panel the common bounding box fills.
  double fill = 0.85;
};

/// An RGB image, row-major, top row first.
struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb; ///< 3 bytes per pixel
};

/// Draws every mesh in its own panel, all from the same camera framed on their common bounds.
Image render_side_by_side(const std::vector<PreviewMesh>& meshes,
                          const PreviewSettings& settings = {});

/// Writes an 8-bit RGB PNG atomically. Throws RunError on failure.
void write_png(const std::string& path, const Image& image);

/// Draws text (ASCII, 5x7 pixel glyphs scaled by `scale`) with its top-left corner at (x, y).
void draw_text(Image& image, int x, int y, const std::string& text, int scale,
               std::array<std::uint8_t, 3> colour);

} // namespace tait::cli
