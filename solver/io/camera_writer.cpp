#include "solver/io/camera_writer.hpp"

#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkStdString.h>
#include <vtkStringArray.h>
#include <vtkTextProperty.h>
#include <vtkTextRenderer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLImageDataWriter.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "solver/io/atomic_file.hpp"
#include "solver/io/vtk_writer.hpp"

namespace ordinate::io {
namespace {

std::string radiance_unit(Units units) {
  return units == Units::si ? "W m^-2 sr^-1" : "radiance (natural units, c = h = 1)";
}

void write_camera_vti(const std::filesystem::path& path, const CameraSpec& cam,
                      const rays::CameraImage& image, const FrequencyBins& bins, Units units) {
  vtkNew<vtkImageData> vti;
  vti->SetExtent(0, image.nx, 0, image.ny, 0, 0);
  const double pixel = cam.perspective ? 1.0 : cam.width / image.nx;
  vti->SetSpacing(pixel, pixel, 1.0);
  const std::size_t n = static_cast<std::size_t>(image.nx) * image.ny;
  const auto add = [&](const std::string& name, const double* values) {
    vtkNew<vtkDoubleArray> a;
    a->SetName(name.c_str());
    a->SetNumberOfTuples(static_cast<vtkIdType>(n));
    for (std::size_t i = 0; i < n; ++i) a->SetValue(static_cast<vtkIdType>(i), values[i]);
    vti->GetCellData()->AddArray(a);
  };
  add("radiance", image.total.data());
  for (std::size_t g = 0; g < image.bins && image.bins > 1; ++g) {
    char name[64];
    std::snprintf(name, sizeof name, "radiance_bin%03zu", g);
    add(name, image.radiance.data() + g * n);
  }
  vtkNew<vtkStringArray> about;
  about->SetName("units");
  about->InsertNextValue("radiance: " + radiance_unit(units) +
                         " (bin-integrated; radiance_binNNN per frequency bin)");
  about->InsertNextValue(std::string("pixels: columns along right = look x up, rows along up; ") +
                         (cam.perspective ? "spacing 1 per pixel (perspective)"
                                          : "spacing in " + unit_names(units).length));
  vti->GetFieldData()->AddArray(about);
  vtkNew<vtkDoubleArray> edges;
  edges->SetName("frequency_edges");
  for (double e : bins.edges) edges->InsertNextValue(e);
  vti->GetFieldData()->AddArray(edges);
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->WriteToOutputStringOn();
  writer->SetInputData(vti);
  writer->SetDataModeToBinary();
  if (writer->Write() != 1)
    throw std::runtime_error("cannot write " + path.string() + ": VTK could not encode it");
  write_file_atomically(path, writer->GetOutputString());
}

/// Inferno (matplotlib's perceptual map), at nine evenly spaced stops.
std::array<unsigned char, 3> colour(double t) {
  static constexpr double stops[9][3] = {{0, 0, 4},      {31, 12, 72},   {85, 15, 109},
                                         {136, 34, 106}, {186, 54, 85},  {227, 89, 51},
                                         {249, 140, 10}, {249, 201, 50}, {252, 255, 164}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 8.0;
  const int i = std::min(static_cast<int>(t), 7);
  const double f = t - i;
  std::array<unsigned char, 3> rgb{};
  for (int c = 0; c < 3; ++c)
    rgb[static_cast<std::size_t>(c)] =
        static_cast<unsigned char>(std::lround(stops[i][c] * (1 - f) + stops[i + 1][c] * f));
  return rgb;
}

/// An RGB canvas, row 0 at the bottom (VTK's and the PNG writer's convention).
struct Canvas {
  int width, height;
  std::vector<unsigned char> rgb;
  Canvas(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(3 * w * h), 255) {}
  void set(int x, int y, const std::array<unsigned char, 3>& c) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    for (int k = 0; k < 3; ++k)
      rgb[static_cast<std::size_t>(3 * (y * width + x) + k)] = c[static_cast<std::size_t>(k)];
  }
  /// Black text with its lower left corner at (x, y), or its right end there (`right`).
  void text(const std::string& s, int x, int y, int size, bool right = false) {
    vtkTextRenderer* renderer = vtkTextRenderer::GetInstance();
    if (!renderer) return;
    vtkNew<vtkTextProperty> prop;
    prop->SetFontSize(size);
    prop->SetColor(0.0, 0.0, 0.0);
    prop->SetBackgroundOpacity(0.0);
    vtkNew<vtkImageData> glyphs;
    int dims[2] = {0, 0};
    if (!renderer->RenderString(prop, vtkStdString(s), glyphs, dims, 72)) return;
    if (right) x -= dims[0];
    const int* extent = glyphs->GetExtent();
    const int row = extent[1] - extent[0] + 1;
    const auto* px = static_cast<const unsigned char*>(glyphs->GetScalarPointer());
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i) {
        const double alpha = px[4 * (j * row + i) + 3] / 255.0;
        if (alpha <= 0.0 || x + i < 0 || y + j < 0 || x + i >= width || y + j >= height) continue;
        unsigned char* c = &rgb[static_cast<std::size_t>(3 * ((y + j) * width + x + i))];
        for (int k = 0; k < 3; ++k)
          c[k] = static_cast<unsigned char>(std::lround(c[k] * (1 - alpha)));
      }
  }
};

void write_camera_png(const std::filesystem::path& path, const CameraSpec& cam,
                      const rays::CameraImage& image, Units units) {
  // Pixels scaled up to at least ~400 wide (and rows to at least 48 high in all).
  const int scale_x = std::max(1, 400 / image.nx);
  const int scale_y = std::max(scale_x, (48 + image.ny - 1) / image.ny);
  const int w = image.nx * scale_x, h = image.ny * scale_y;
  const int bar_h = std::max(h, 160), margin = 12, title = 28;
  const int width = margin + w + 24 + 20 + 90 + margin,
            height = margin + std::max(h, bar_h) + title + 20;
  Canvas canvas(width, height);
  const double top = *std::max_element(image.total.begin(), image.total.end());
  const double scale = top > 0.0 ? 1.0 / top : 0.0;
  const int y0 = margin + 20;  // room below for the unit's label
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < w; ++i)
      canvas.set(
          margin + i, y0 + j,
          colour(image.total[static_cast<std::size_t>((j / scale_y) * image.nx + i / scale_x)] *
                 scale));
  // The colour bar, 0 to the image's largest value, with five labels.
  const int bx = margin + w + 24;
  for (int j = 0; j < bar_h; ++j)
    for (int i = 0; i < 20; ++i)
      canvas.set(bx + i, y0 + j, colour(static_cast<double>(j) / (bar_h - 1)));
  for (int t = 0; t <= 4; ++t) {
    char label[32];
    std::snprintf(label, sizeof label, "%.3g", top * t / 4.0);
    const int y = y0 + t * (bar_h - 1) / 4;
    for (int i = 20; i < 24; ++i) canvas.set(bx + i, y, {0, 0, 0});
    canvas.text(label, bx + 27, std::max(0, y - 5), 11);
  }
  canvas.text(radiance_unit(units), width - margin, 4, 11, true);
  canvas.text("camera \"" + cam.name + "\": radiance" +
                  (image.bins > 1 ? ", summed over " + std::to_string(image.bins) + " bins" : ""),
              margin, y0 + std::max(h, bar_h) + 8, 14);
  vtkNew<vtkImageData> png;
  png->SetDimensions(width, height, 1);
  png->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  std::copy(canvas.rgb.begin(), canvas.rgb.end(),
            static_cast<unsigned char*>(png->GetScalarPointer()));
  vtkNew<vtkPNGWriter> writer;
  writer->WriteToMemoryOn();
  writer->SetInputData(png);
  writer->Write();
  vtkUnsignedCharArray* bytes = writer->GetResult();
  if (!bytes || bytes->GetNumberOfTuples() == 0)
    throw std::runtime_error("cannot write " + path.string() + ": VTK could not encode it");
  write_file_atomically(path,
                        std::string_view(reinterpret_cast<const char*>(bytes->GetPointer(0)),
                                         static_cast<std::size_t>(bytes->GetNumberOfTuples())));
}

}  // namespace

std::vector<std::string> write_camera(const std::filesystem::path& dir,
                                      const std::string& scene_name, const CameraSpec& camera,
                                      const rays::CameraImage& image, const FrequencyBins& bins,
                                      Units units) {
  const std::string vti = rays::camera_file(scene_name, camera.name, "vti"),
                    png = rays::camera_file(scene_name, camera.name, "png");
  write_camera_vti(dir / vti, camera, image, bins, units);
  write_camera_png(dir / png, camera, image, units);
  return {vti, png};
}

}  // namespace ordinate::io
