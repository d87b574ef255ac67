#include "solver/io/vtk_writer.hpp"

#include "solver/io/atomic_file.hpp"

#include <algorithm>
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

/// True when a [bin][cell] field holds the same values in every bin.
bool same_in_every_bin(const std::vector<double>& field, std::size_t cells) {
  for (std::size_t i = cells; i < field.size(); ++i)
    if (field[i] != field[i % cells]) return false;
  return true;
}

}  // namespace

UnitNames unit_names(Units units) {
  if (units == Units::si) return {"m", "W m^-2", "J m^-3", "m^-3", "m^-1"};
  return {"length", "radiance*sr (natural units, c = h = 1)", "energy/length^3 (c = h = 1)",
          "1/length^3 (c = h = 1)", "1/length"};
}

std::filesystem::path write_vti(const std::filesystem::path& dir, const std::string& name, int step, double time,
                                const mesh::StructuredGrid& grid, const MomentFields& m,
                                const MaterialFields& materials, const FrequencyBins& bins, Units units,
                                const std::vector<ExtraArray>& extra) {
  // Every axis is written as cells: an axis a 1D or 2D grid does not resolve is one cell
  // of unit width, as the solver treats it. A 2D run is then a slab one cell thick, and
  // filters that need a thickness (a z-normal slice, a volume integral) see its cells.
  vtkNew<vtkImageData> image;
  image->SetDimensions(static_cast<int>(grid.cells(0)) + 1, static_cast<int>(grid.cells(1)) + 1,
                       static_cast<int>(grid.cells(2)) + 1);
  image->SetOrigin(grid.lower(0), grid.lower(1), grid.lower(2));
  image->SetSpacing(grid.spacing(0), grid.spacing(1), grid.spacing(2));
  const std::size_t n = grid.cell_count();
  static const char* const kVector[3] = {"X", "Y", "Z"};
  static const char* const kTensor[9] = {"XX", "XY", "XZ", "YX", "YY", "YZ", "ZX", "ZY", "ZZ"};
  add_array(image, "incident_radiation", m.incident_radiation.data(), n, 1);
  add_array(image, "energy_density", m.energy_density.data(), n, 1);
  add_array(image, "photon_density", m.photon_density.data(), n, 1);
  add_array(image, "vector_irradiance", m.irradiance.data(), n, 3, kVector);
  add_array(image, "pressure_tensor", m.pressure.data(), n, 9, kTensor);
  // Material fields: one array where a field is the same in every bin, else one per bin
  // (sigma_t_bin003): a single array never stands for bins it does not describe.
  std::vector<double> sigma_t(materials.sigma_a.size());
  for (std::size_t i = 0; i < sigma_t.size(); ++i) sigma_t[i] = materials.sigma_a[i] + materials.sigma_s[i];
  const std::vector<std::pair<const char*, const std::vector<double>*>> per_bin{
      {"sigma_a", &materials.sigma_a}, {"sigma_s", &materials.sigma_s}, {"sigma_t", &sigma_t},
      {"eta", &materials.eta},         {"emission", &materials.source}};
  for (const auto& [label, field] : per_bin) {
    if (bins.count() == 1 || same_in_every_bin(*field, n)) {
      add_array(image, label, field->data(), n, 1);
      continue;
    }
    for (std::size_t g = 0; g < bins.count(); ++g) {
      char binned[64];
      std::snprintf(binned, sizeof binned, "%s_bin%03zu", label, g);
      add_array(image, binned, field->data() + g * n, n, 1);
    }
  }
  if (materials.thermal) add_array(image, "temperature", materials.temperature.data(), n, 1);
  for (std::size_t g = 0; g < bins.count() && !m.bin_incident_radiation.empty(); ++g) {
    char label[64];
    std::snprintf(label, sizeof label, "incident_radiation_bin%03zu", g);
    add_array(image, label, m.bin_incident_radiation.data() + g * n, n, 1);
    std::snprintf(label, sizeof label, "energy_density_bin%03zu", g);
    add_array(image, label, m.bin_energy_density.data() + g * n, n, 1);
  }

  for (const ExtraArray& a : extra) add_array(image, a.name.c_str(), a.values->data(), n, 1);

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
        "pressure_tensor: " + u.energy_density, "sigma_a: " + u.inverse_length, "sigma_s: " + u.inverse_length,
        "sigma_t: " + u.inverse_length, std::string("eta: dimensionless"),
        "emission: " + u.radiance_integrated + " per sr per " + u.length + " (bin-integrated, radiance form)",
        std::string(units == Units::si ? "temperature: K" : "temperature: energy (k = 1)") +
            " (NaN where a cell does not emit)",
        std::string("*_binNNN: the field in frequency bin NNN (frequency_edges, frequency_centers)")})
    unit_array->InsertNextValue(s);
  for (const ExtraArray& a : extra) unit_array->InsertNextValue(a.name + ": " + a.units);
  image->GetFieldData()->AddArray(unit_array);
  vtkNew<vtkDoubleArray> edges, centers;
  edges->SetName("frequency_edges");
  for (double e : bins.edges) edges->InsertNextValue(e);
  image->GetFieldData()->AddArray(edges);
  centers->SetName("frequency_centers");
  for (std::size_t g = 0; g < bins.count(); ++g) centers->InsertNextValue(bins.center(g));
  image->GetFieldData()->AddArray(centers);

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
