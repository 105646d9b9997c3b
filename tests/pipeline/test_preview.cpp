// The preview renderer: a lit sphere lands in the middle of its panel, the PNG decodes back to
// the same pixels.
#include <gtest/gtest.h>

#include <zlib.h>

#include <cmath>

#include "tait/numbers.h"

#include "preview.h"
#include "run_command.h"
#include "test_support.h"

namespace tait {
namespace {

cli::PreviewMesh uv_sphere(float radius, int rings, int segments) {
  cli::PreviewMesh mesh;
  mesh.label = "sphere";
  const float pi = tait::pi_v<float>;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const float theta = pi * r / rings, phi = 2 * pi * s / segments;
      const std::array<float, 3> n{std::sin(theta) * std::cos(phi), std::cos(theta),
                                   std::sin(theta) * std::sin(phi)};
      mesh.normals.push_back(n);
      mesh.vertices.push_back({radius * n[0], radius * n[1], radius * n[2]});
    }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const auto a = static_cast<std::uint32_t>(r * segments + s);
      const auto b = static_cast<std::uint32_t>(r * segments + (s + 1) % segments);
      const auto c = a + segments, d = b + segments;
      mesh.triangles.push_back({a, c, b});
      mesh.triangles.push_back({b, c, d});
    }
  return mesh;
}

std::array<std::uint8_t, 3> pixel(const cli::Image& image, int x, int y) {
  const auto* p = &image.rgb[3 * (static_cast<std::size_t>(y) * image.width + x)];
  return {p[0], p[1], p[2]};
}

TEST(Preview, SpheresFillTheirPanelsCentreNotCorners) {
  const auto sphere = uv_sphere(0.5f, 24, 48);
  cli::PreviewSettings settings;
  const cli::Image image = cli::render_side_by_side({sphere, sphere}, settings);
  ASSERT_EQ(image.width, 2 * settings.panel_width);
  ASSERT_EQ(image.height, settings.panel_height);
  const auto background = pixel(image, settings.panel_width - 3, image.height - 3);
  for (int panel = 0; panel < 2; ++panel) {
    const int cx = panel * settings.panel_width + settings.panel_width / 2;
    const int cy = (settings.panel_height + 30) / 2;
    EXPECT_NE(pixel(image, cx, cy), background) << "panel " << panel;
    // Blue water dominates where the sphere is.
    const auto c = pixel(image, cx, cy);
    EXPECT_GT(c[2], c[0]);
  }
  // The label is drawn in dark pixels near the top-left of the first panel.
  int dark = 0;
  for (int y = 0; y < 30; ++y)
    for (int x = 0; x < 120; ++x)
      dark += pixel(image, x, y)[0] < 100;
  EXPECT_GT(dark, 20);
}

TEST(Preview, PngDecodesToTheSamePixels) {
  test::ScratchDir dir("png");
  cli::PreviewSettings settings;
  settings.panel_width = 64;
  settings.panel_height = 48;
  const cli::Image image = cli::render_side_by_side({uv_sphere(1.f, 8, 16)}, settings);
  const std::string path = dir.file("p.png");
  cli::write_png(path, image);
  const std::string png = test::slurp(path);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // Walk the chunks, check each CRC, collect IDAT.
  std::size_t at = 8;
  std::string idat;
  int width = 0, height = 0;
  auto be32 = [&](std::size_t i) {
    return (std::uint32_t(std::uint8_t(png[i])) << 24) |
           (std::uint32_t(std::uint8_t(png[i + 1])) << 16) |
           (std::uint32_t(std::uint8_t(png[i + 2])) << 8) | std::uint32_t(std::uint8_t(png[i + 3]));
  };
  while (at + 12 <= png.size()) {
    const std::uint32_t length = be32(at);
    const std::string type = png.substr(at + 4, 4);
    const std::string data = png.substr(at + 8, length);
    const auto crc = crc32(0L, reinterpret_cast<const Bytef*>(png.data() + at + 4), length + 4);
    EXPECT_EQ(crc, be32(at + 8 + length)) << type;
    if (type == "IHDR") {
      width = static_cast<int>(be32(at + 8));
      height = static_cast<int>(be32(at + 12));
    }
    if (type == "IDAT") idat += data;
    at += 12 + length;
  }
  ASSERT_EQ(width, image.width);
  ASSERT_EQ(height, image.height);
  std::string raw(static_cast<std::size_t>(height) * (1 + 3 * width), '\0');
  uLongf raw_size = raw.size();
  ASSERT_EQ(uncompress(reinterpret_cast<Bytef*>(raw.data()), &raw_size,
                       reinterpret_cast<const Bytef*>(idat.data()), idat.size()),
            Z_OK);
  ASSERT_EQ(raw_size, raw.size());
  for (int y = 0; y < height; ++y) {
    ASSERT_EQ(raw[y * (1 + 3 * width)], 0) << "filter type of row " << y;
    for (int x = 0; x < 3 * width; ++x)
      ASSERT_EQ(std::uint8_t(raw[y * (1 + 3 * width) + 1 + x]), image.rgb[3 * y * width + x]);
  }
}

} // namespace
} // namespace tait
