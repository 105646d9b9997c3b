#include "preview.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tait/atomic_file.h"
#include "tait/errors.h"
#include "tait/numbers.h"

namespace tait::cli {
namespace {

using Vec3 = std::array<double, 3>;

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec3 normalised(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return n > 0 ? Vec3{a[0] / n, a[1] / n, a[2] / n} : Vec3{0, 0, 0};
}

// Colours (sRGB 0-255) and lighting; chosen to read well on screens and in print.
constexpr std::array<std::uint8_t, 3> kBackground{245, 245, 242};
constexpr std::array<std::uint8_t, 3> kLabel{30, 30, 30};
constexpr Vec3 kWater{0.30, 0.55, 0.85};
constexpr double kAmbient = 0.25; // light from everywhere, so back-facing parts are not black
constexpr double kSpecular = 0.35;
constexpr double kShininess = 40.0;
constexpr int kLabelScale = 2;
constexpr int kLabelMargin = 8; // px

// 5x7 glyphs for ASCII 32..126, one byte per row, low 5 bits used (bit 4 = leftmost column).
// Hand-drawn for this project.
constexpr std::uint8_t kFont[95][7] = {
    {0, 0, 0, 0, 0, 0, 0},        // ' '
    {4, 4, 4, 4, 4, 0, 4},        // !
    {10, 10, 0, 0, 0, 0, 0},      // "
    {10, 31, 10, 10, 31, 10, 0},  // #
    {4, 15, 20, 14, 5, 30, 4},    // $
    {24, 25, 2, 4, 8, 19, 3},     // %
    {8, 20, 20, 8, 21, 18, 13},   // &
    {4, 4, 0, 0, 0, 0, 0},        // '
    {2, 4, 8, 8, 8, 4, 2},        // (
    {8, 4, 2, 2, 2, 4, 8},        // )
    {0, 4, 21, 14, 21, 4, 0},     // *
    {0, 4, 4, 31, 4, 4, 0},       // +
    {0, 0, 0, 0, 12, 4, 8},       // ,
    {0, 0, 0, 31, 0, 0, 0},       // -
    {0, 0, 0, 0, 0, 12, 12},      // .
    {1, 1, 2, 4, 8, 16, 16},      // /
    {14, 17, 19, 21, 25, 17, 14}, // 0
    {4, 12, 4, 4, 4, 4, 14},      // 1
    {14, 17, 1, 2, 4, 8, 31},     // 2
    {31, 2, 4, 2, 1, 17, 14},     // 3
    {2, 6, 10, 18, 31, 2, 2},     // 4
    {31, 16, 30, 1, 1, 17, 14},   // 5
    {6, 8, 16, 30, 17, 17, 14},   // 6
    {31, 1, 2, 4, 8, 8, 8},       // 7
    {14, 17, 17, 14, 17, 17, 14}, // 8
    {14, 17, 17, 15, 1, 2, 12},   // 9
    {0, 12, 12, 0, 12, 12, 0},    // :
    {0, 12, 12, 0, 12, 4, 8},     // ;
    {2, 4, 8, 16, 8, 4, 2},       // <
    {0, 0, 31, 0, 31, 0, 0},      // =
    {8, 4, 2, 1, 2, 4, 8},        // >
    {14, 17, 1, 2, 4, 0, 4},      // ?
    {14, 17, 1, 13, 21, 21, 14},  // @
    {14, 17, 17, 31, 17, 17, 17}, // A
    {30, 17, 17, 30, 17, 17, 30}, // B
    {14, 17, 16, 16, 16, 17, 14}, // C
    {28, 18, 17, 17, 17, 18, 28}, // D
    {31, 16, 16, 30, 16, 16, 31}, // E
    {31, 16, 16, 30, 16, 16, 16}, // F
    {14, 17, 16, 23, 17, 17, 15}, // G
    {17, 17, 17, 31, 17, 17, 17}, // H
    {14, 4, 4, 4, 4, 4, 14},      // I
    {7, 2, 2, 2, 2, 18, 12},      // J
    {17, 18, 20, 24, 20, 18, 17}, // K
    {16, 16, 16, 16, 16, 16, 31}, // L
    {17, 27, 21, 21, 17, 17, 17}, // M
    {17, 17, 25, 21, 19, 17, 17}, // N
    {14, 17, 17, 17, 17, 17, 14}, // O
    {30, 17, 17, 30, 16, 16, 16}, // P
    {14, 17, 17, 17, 21, 18, 13}, // Q
    {30, 17, 17, 30, 20, 18, 17}, // R
    {15, 16, 16, 14, 1, 1, 30},   // S
    {31, 4, 4, 4, 4, 4, 4},       // T
    {17, 17, 17, 17, 17, 17, 14}, // U
    {17, 17, 17, 17, 17, 10, 4},  // V
    {17, 17, 17, 21, 21, 21, 10}, // W
    {17, 17, 10, 4, 10, 17, 17},  // X
    {17, 17, 17, 10, 4, 4, 4},    // Y
    {31, 1, 2, 4, 8, 16, 31},     // Z
    {14, 8, 8, 8, 8, 8, 14},      // [
    {16, 16, 8, 4, 2, 1, 1},      // backslash
    {14, 2, 2, 2, 2, 2, 14},      // ]
    {4, 10, 17, 0, 0, 0, 0},      // ^
    {0, 0, 0, 0, 0, 0, 31},       // _
    {8, 4, 0, 0, 0, 0, 0},        // `
    {0, 0, 14, 1, 15, 17, 15},    // a
    {16, 16, 22, 25, 17, 17, 30}, // b
    {0, 0, 14, 16, 16, 17, 14},   // c
    {1, 1, 13, 19, 17, 17, 15},   // d
    {0, 0, 14, 17, 31, 16, 14},   // e
    {6, 9, 8, 28, 8, 8, 8},       // f
    {0, 15, 17, 17, 15, 1, 14},   // g
    {16, 16, 22, 25, 17, 17, 17}, // h
    {4, 0, 12, 4, 4, 4, 14},      // i
    {2, 0, 6, 2, 2, 18, 12},      // j
    {16, 16, 18, 20, 24, 20, 18}, // k
    {12, 4, 4, 4, 4, 4, 14},      // l
    {0, 0, 26, 21, 21, 17, 17},   // m
    {0, 0, 22, 25, 17, 17, 17},   // n
    {0, 0, 14, 17, 17, 17, 14},   // o
    {0, 0, 30, 17, 30, 16, 16},   // p
    {0, 0, 13, 19, 15, 1, 1},     // q
    {0, 0, 22, 25, 16, 16, 16},   // r
    {0, 0, 14, 16, 14, 1, 30},    // s
    {8, 8, 28, 8, 8, 9, 6},       // t
    {0, 0, 17, 17, 17, 19, 13},   // u
    {0, 0, 17, 17, 17, 10, 4},    // v
    {0, 0, 17, 17, 21, 21, 10},   // w
    {0, 0, 17, 10, 4, 10, 17},    // x
    {0, 0, 17, 17, 15, 1, 14},    // y
    {0, 0, 31, 2, 4, 8, 31},      // z
    {2, 4, 4, 8, 4, 4, 2},        // {
    {4, 4, 4, 4, 4, 4, 4},        // |
    {8, 4, 4, 2, 4, 4, 8},        // }
    {0, 0, 8, 21, 2, 0, 0},       // ~
};

void put_pixel(Image& image, int x, int y, std::array<std::uint8_t, 3> colour) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
  auto* p = &image.rgb[3 * (static_cast<std::size_t>(y) * image.width + x)];
  p[0] = colour[0];
  p[1] = colour[1];
  p[2] = colour[2];
}

// The camera: an orthographic view along -forward, framed on a bounding box.
struct Camera {
  Vec3 right, up, forward, centre;
  double scale; // px per metre
  double cx, cy;

  std::array<double, 3> project(const Vec3& p) const {
    const Vec3 d = sub(p, centre);
    return {cx + scale * dot(d, right), cy - scale * dot(d, up), dot(d, forward)};
  }
};

Camera frame_camera(const std::vector<PreviewMesh>& meshes, const PreviewSettings& settings,
                    int label_height) {
  constexpr double kDegree = kRadiansPerDegree;
  const double az = settings.azimuth * kDegree, el = settings.elevation * kDegree;
  Camera camera;
  // Looking from the viewer towards the scene; y is up (docs/architecture.md, units and axes).
  const Vec3 towards_viewer{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  camera.forward = normalised(Vec3{-towards_viewer[0], -towards_viewer[1], -towards_viewer[2]});
  camera.right = normalised(cross(camera.forward, Vec3{0, 1, 0}));
  camera.up = cross(camera.right, camera.forward);
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(),
          std::numeric_limits<double>::max()};
  Vec3 hi{-lo[0], -lo[1], -lo[2]};
  bool any = false;
  for (const auto& mesh : meshes)
    for (const auto& v : mesh.vertices) {
      any = true;
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], static_cast<double>(v[c]));
        hi[c] = std::max(hi[c], static_cast<double>(v[c]));
      }
    }
  if (!any) lo = hi = Vec3{0, 0, 0};
  camera.centre = {(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2};
  // Extent of the box's corners on the image plane.
  double extent_x = 0, extent_y = 0;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 p{corner & 1 ? hi[0] : lo[0], corner & 2 ? hi[1] : lo[1],
                 corner & 4 ? hi[2] : lo[2]};
    const Vec3 d = sub(p, camera.centre);
    extent_x = std::max(extent_x, std::abs(dot(d, camera.right)));
    extent_y = std::max(extent_y, std::abs(dot(d, camera.up)));
  }
  const double usable_h = settings.panel_height - label_height;
  const double sx = extent_x > 0 ? settings.fill * settings.panel_width / (2 * extent_x) : 1.0;
  const double sy = extent_y > 0 ? settings.fill * usable_h / (2 * extent_y) : 1.0;
  camera.scale = std::min(sx, sy);
  camera.cx = settings.panel_width / 2.0;
  camera.cy = label_height + usable_h / 2.0;
  return camera;
}

void draw_mesh(Image& image, std::vector<double>& depth, int x0, const PreviewMesh& mesh,
               const Camera& camera, const PreviewSettings& settings) {
  const Vec3 light = normalised(Vec3{-0.4, 1.0, 0.6}); // from the upper left, in front
  const Vec3 to_viewer{-camera.forward[0], -camera.forward[1], -camera.forward[2]};
  const Vec3 half =
      normalised(Vec3{light[0] + to_viewer[0], light[1] + to_viewer[1], light[2] + to_viewer[2]});
  std::vector<std::array<double, 3>> screen(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    screen[i] = camera.project({mesh.vertices[i][0], mesh.vertices[i][1], mesh.vertices[i][2]});
  const bool smooth = mesh.normals.size() == mesh.vertices.size();
  auto shade = [&](const Vec3& n_in) {
    Vec3 n = normalised(n_in);
    // Two-sided lighting: an open or inward-facing patch still reads as a surface.
    if (dot(n, to_viewer) < 0) n = {-n[0], -n[1], -n[2]};
    const double diffuse = std::max(0.0, dot(n, light));
    const double specular = std::pow(std::max(0.0, dot(n, half)), kShininess);
    std::array<std::uint8_t, 3> c;
    for (int k = 0; k < 3; ++k) {
      const double v = kWater[k] * (kAmbient + (1 - kAmbient) * diffuse) + kSpecular * specular;
      c[k] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 1.0) * 255.0 + 0.5);
    }
    return c;
  };
  for (const auto& t : mesh.triangles) {
    if (t[0] >= screen.size() || t[1] >= screen.size() || t[2] >= screen.size()) continue;
    const auto &a = screen[t[0]], &b = screen[t[1]], &c = screen[t[2]];
    const double area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    if (std::abs(area) < 1e-12) continue;
    const int xmin = std::max(0, static_cast<int>(std::floor(std::min({a[0], b[0], c[0]}))));
    const int xmax = std::min(settings.panel_width - 1,
                              static_cast<int>(std::ceil(std::max({a[0], b[0], c[0]}))));
    const int ymin = std::max(0, static_cast<int>(std::floor(std::min({a[1], b[1], c[1]}))));
    const int ymax = std::min(settings.panel_height - 1,
                              static_cast<int>(std::ceil(std::max({a[1], b[1], c[1]}))));
    Vec3 face_normal{0, 0, 0};
    if (!smooth) {
      const auto& p0 = mesh.vertices[t[0]];
      const auto& p1 = mesh.vertices[t[1]];
      const auto& p2 = mesh.vertices[t[2]];
      face_normal = cross(Vec3{p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]},
                          Vec3{p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]});
    }
    for (int y = ymin; y <= ymax; ++y)
      for (int x = xmin; x <= xmax; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
        const double w1 = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const double z = w0 * a[2] + w1 * b[2] + w2 * c[2];
        double& stored = depth[static_cast<std::size_t>(y) * settings.panel_width + x];
        if (z >= stored) continue;
        stored = z;
        Vec3 n = face_normal;
        if (smooth)
          for (int k = 0; k < 3; ++k)
            n[k] = w0 * mesh.normals[t[0]][k] + w1 * mesh.normals[t[1]][k] +
                   w2 * mesh.normals[t[2]][k];
        put_pixel(image, x0 + x, y, shade(n));
      }
  }
}

// PNG chunk: length, type, data, CRC of type and data (PNG specification, section 5.3).
void append_chunk(std::string& png, const char* type, const std::string& data) {
  auto put32 = [&](std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8)
      png.push_back(static_cast<char>((v >> shift) & 0xff));
  };
  put32(static_cast<std::uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  png += body;
  put32(static_cast<std::uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size()))));
}

} // namespace

void draw_text(Image& image, int x, int y, const std::string& text, int scale,
               std::array<std::uint8_t, 3> colour) {
  int pen = x;
  for (char ch : text) {
    const int code = static_cast<unsigned char>(ch);
    if (code >= 32 && code < 127) {
      for (int row = 0; row < 7; ++row)
        for (int col = 0; col < 5; ++col)
          if (kFont[code - 32][row] & (16 >> col))
            for (int dy = 0; dy < scale; ++dy)
              for (int dx = 0; dx < scale; ++dx)
                put_pixel(image, pen + col * scale + dx, y + row * scale + dy, colour);
    }
    pen += 6 * scale;
  }
}

Image render_side_by_side(const std::vector<PreviewMesh>& meshes, const PreviewSettings& settings) {
  Image image;
  image.width = settings.panel_width * static_cast<int>(std::max<std::size_t>(meshes.size(), 1));
  image.height = settings.panel_height;
  image.rgb.resize(static_cast<std::size_t>(image.width) * image.height * 3);
  for (std::size_t i = 0; i < image.rgb.size(); i += 3) {
    image.rgb[i] = kBackground[0];
    image.rgb[i + 1] = kBackground[1];
    image.rgb[i + 2] = kBackground[2];
  }
  const int label_height = 7 * kLabelScale + 2 * kLabelMargin;
  const Camera camera = frame_camera(meshes, settings, label_height);
  std::vector<double> depth;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const int x0 = static_cast<int>(m) * settings.panel_width;
    depth.assign(static_cast<std::size_t>(settings.panel_width) * settings.panel_height,
                 std::numeric_limits<double>::infinity());
    draw_mesh(image, depth, x0, meshes[m], camera, settings);
    draw_text(image, x0 + kLabelMargin, kLabelMargin, meshes[m].label, kLabelScale, kLabel);
    // A thin separator between panels.
    if (m > 0)
      for (int y = 0; y < image.height; ++y)
        put_pixel(image, x0, y, {200, 200, 200});
  }
  return image;
}

void write_png(const std::string& path, const Image& image) {
  // Scanlines each prefixed by filter type 0 (none), deflated as one IDAT chunk.
  std::string raw;
  raw.reserve(static_cast<std::size_t>(image.height) * (1 + 3 * image.width));
  for (int y = 0; y < image.height; ++y) {
    raw.push_back('\0');
    raw.append(
        reinterpret_cast<const char*>(&image.rgb[3 * static_cast<std::size_t>(y) * image.width]),
        3 * static_cast<std::size_t>(image.width));
  }
  uLongf compressed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string compressed(compressed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(compressed.data()), &compressed_size,
                reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()),
                Z_BEST_COMPRESSION) != Z_OK)
    throw RunError(path + ": PNG compression failed");
  compressed.resize(compressed_size);

  std::string png("\x89PNG\r\n\x1a\n", 8);
  std::string header;
  auto put32 = [&](std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8)
      header.push_back(static_cast<char>((v >> shift) & 0xff));
  };
  put32(static_cast<std::uint32_t>(image.width));
  put32(static_cast<std::uint32_t>(image.height));
  header +=
      std::string("\x08\x02\x00\x00\x00", 5); // 8-bit depth, RGB, deflate, no filter, no interlace
  append_chunk(png, "IHDR", header);
  append_chunk(png, "IDAT", compressed);
  append_chunk(png, "IEND", "");
  write_file_atomically(path, png);
}

} // namespace tait::cli
