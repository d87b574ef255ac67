#include "solver/io/vtk_writer.hpp"

#include "solver/io/atomic_file.hpp"

#include <cstdio>
#include <sstream>

#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkStringArray.h>
#include <vtkXMLImageDataWriter.h>

namespace ordinate::io {
namespace {

void add_array(vtkImageData* image, const char* name, const double* data, std::size_t cells, int components,
               const char* const* component_names = nullptr) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(static_cast<vtkIdType>(cells));
  for (int c = 0; c < components && component_names; ++c) a->SetComponentName(c, component_names[c]);
  for (std::size_t i = 0; i < cells * static_cast<std::size_t>(components); ++i)
    a->SetValue(static_cast<vtkIdType>(i), data[i]);
  image->GetCellData()->AddArray(a);
}

}  // namespace

UnitNames unit_names(Units units) {
  if (units == Units::si) return {"m", "W m^-2", "J m^-3", "m^-3", "m^-1"};
  return {"length", "radiance*sr (natural units, c = h = 1)", "energy/length^3 (c = h = 1)",
          "1/length^3 (c = h = 1)", "1/length"};
}

std::filesystem::path write_vti(const std::filesystem::path& dir, const std::string& name, int step, double time,
                                const mesh::StructuredGrid& grid, const MomentFields& m,
                                const MaterialFields& materials, const FrequencyBins& bins, Units units) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(static_cast<int>(grid.cells(0)) + 1, grid.dimension() >= 2 ? static_cast<int>(grid.cells(1)) + 1 : 1,
                       grid.dimension() >= 3 ? static_cast<int>(grid.cells(2)) + 1 : 1);
  image->SetOrigin(grid.lower(0), grid.dimension() >= 2 ? grid.lower(1) : 0.0, grid.dimension() >= 3 ? grid.lower(2) : 0.0);
  image->SetSpacing(grid.spacing(0), grid.spacing(1), grid.spacing(2));
  const std::size_t n = grid.cell_count();
  static const char* const kVector[3] = {"X", "Y", "Z"};
  static const char* const kTensor[9] = {"XX", "XY", "XZ", "YX", "YY", "YZ", "ZX", "ZY", "ZZ"};
  add_array(image, "incident_radiation", m.incident_radiation.data(), n, 1);
  add_array(image, "energy_density", m.energy_density.data(), n, 1);
  add_array(image, "photon_density", m.photon_density.data(), n, 1);
  add_array(image, "vector_irradiance", m.irradiance.data(), n, 3, kVector);
  add_array(image, "pressure_tensor", m.pressure.data(), n, 9, kTensor);
  // Material fields of the first bin: sigma_t, sigma_s, and the index of refraction.
  std::vector<double> sigma_t(n);
  for (std::size_t c = 0; c < n; ++c) sigma_t[c] = materials.sigma_a[c] + materials.sigma_s[c];
  add_array(image, "sigma_t", sigma_t.data(), n, 1);
  add_array(image, "sigma_s", materials.sigma_s.data(), n, 1);
  add_array(image, "eta", materials.eta.data(), n, 1);
  for (std::size_t g = 0; g < bins.count() && !m.bin_incident_radiation.empty(); ++g) {
    char label[64];
    std::snprintf(label, sizeof label, "incident_radiation_bin%03zu", g);
    add_array(image, label, m.bin_incident_radiation.data() + g * n, n, 1);
    std::snprintf(label, sizeof label, "energy_density_bin%03zu", g);
    add_array(image, label, m.bin_energy_density.data() + g * n, n, 1);
  }

  vtkNew<vtkDoubleArray> time_value;
  time_value->SetName("TimeValue");
  time_value->InsertNextValue(time);
  image->GetFieldData()->AddArray(time_value);
  const UnitNames u = unit_names(units);
  vtkNew<vtkStringArray> unit_array;
  unit_array->SetName("units");
  for (const std::string& s :
       {"length: " + u.length, "incident_radiation: " + u.radiance_integrated, "energy_density: " + u.energy_density,
        "photon_density: " + u.photon_density, "vector_irradiance: " + u.radiance_integrated,
        "pressure_tensor: " + u.energy_density, "sigma_t: " + u.inverse_length, "sigma_s: " + u.inverse_length,
        std::string("eta: dimensionless")})
    unit_array->InsertNextValue(s);
  image->GetFieldData()->AddArray(unit_array);
  vtkNew<vtkDoubleArray> edges;
  edges->SetName("frequency_edges");
  for (double e : bins.edges) edges->InsertNextValue(e);
  image->GetFieldData()->AddArray(edges);

  char file[512];
  std::snprintf(file, sizeof file, "%s_%04d.vti", name.c_str(), step);
  const std::filesystem::path final_path = dir / file;
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->WriteToOutputStringOn();
  writer->SetInputData(image);
  writer->SetDataModeToBinary();
  if (writer->Write() != 1) throw std::runtime_error("cannot write " + final_path.string() + ": VTK could not encode it");
  write_file_atomically(final_path, writer->GetOutputString());
  return final_path;
}

namespace {

/// A string as XML attribute text. Problem names are plain file stems already (the
/// deck reader refuses the rest); this keeps the file well formed whatever it is given.
std::string xml_attribute(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

void write_pvd(const std::filesystem::path& dir, const std::string& name,
               const std::vector<std::pair<double, std::string>>& steps) {
  std::ostringstream out;
  {
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
           "  <Collection>\n";
    for (const auto& [t, f] : steps) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", t);
      out << "    <DataSet timestep=\"" << buf << "\" group=\"\" part=\"0\" file=\"" << xml_attribute(f) << "\"/>\n";
    }
    out << "  </Collection>\n</VTKFile>\n";
  }
  write_file_atomically(dir / (name + ".pvd"), out.str());
}

}  // namespace ordinate::io
