#include "solver/io/vtk_writer.hpp"

#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkStringArray.h>
#include <vtkXMLImageDataWriter.h>

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "solver/io/atomic_file.hpp"

namespace ordinate::io {
namespace {

void add_array(vtkImageData* image, const char* name, const double* data, std::size_t cells,
               int components, const char* const* component_names = nullptr) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(static_cast<vtkIdType>(cells));
  for (int c = 0; c < components && component_names; ++c)
    a->SetComponentName(c, component_names[c]);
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
  if (units == Units::si) return {"m", "W m^-2", "J m^-3", "m^-3", "m^-1", "W m^-3"};
  return {"length",
          "radiance*sr (natural units, c = h = 1)",
          "energy/length^3 (c = h = 1)",
          "1/length^3 (c = h = 1)",
          "1/length",
          "radiance*sr/length (natural units, c = h = 1)"};
}

BinnedFields binned_fields(const MaterialFields& m, const FrequencyBins& bins) {
  std::vector<double> sigma_t(m.sigma_a.size());
  for (std::size_t i = 0; i < sigma_t.size(); ++i) sigma_t[i] = m.sigma_a[i] + m.sigma_s[i];
  const std::vector<double>* fields[5] = {&m.sigma_a, &m.sigma_s, &sigma_t, &m.eta, &m.source};
  BinnedFields binned{};
  for (int f = 0; f < 5; ++f)
    binned[f] = bins.count() > 1 && !same_in_every_bin(*fields[f], m.cells);
  return binned;
}

namespace {

/// One time level's image: the cells of `grid`, whose first is cell `first` of the whole
/// grid (a piece's extent starts there; zeros for the whole grid).
vtkNew<vtkImageData> image_of(double time, const mesh::StructuredGrid& grid,
                              const std::array<std::size_t, 3>& first, const MomentFields& m,
                              const MaterialFields& materials, const BinnedFields& binned,
                              const FrequencyBins& bins, Units units,
                              const std::vector<ExtraArray>& extra) {
  // Every axis is written as cells: an axis a 1D or 2D grid does not resolve is one cell
  // of unit width, as the solver treats it. A 2D run is then a slab one cell thick, and
  // filters that need a thickness (a z-normal slice, a volume integral) see its cells.
  vtkNew<vtkImageData> image;
  int extent[6];
  for (int a = 0; a < 3; ++a) {
    extent[2 * a] = static_cast<int>(first[a]);
    extent[2 * a + 1] = static_cast<int>(first[a] + grid.cells(a));
  }
  image->SetExtent(extent);
  image->SetOrigin(grid.lower(0) - grid.spacing(0) * static_cast<double>(first[0]),
                   grid.lower(1) - grid.spacing(1) * static_cast<double>(first[1]),
                   grid.lower(2) - grid.spacing(2) * static_cast<double>(first[2]));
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
  for (std::size_t i = 0; i < sigma_t.size(); ++i)
    sigma_t[i] = materials.sigma_a[i] + materials.sigma_s[i];
  const std::pair<const char*, const std::vector<double>*> per_bin[5]{
      {"sigma_a", &materials.sigma_a},
      {"sigma_s", &materials.sigma_s},
      {"sigma_t", &sigma_t},
      {"eta", &materials.eta},
      {"emission", &materials.source}};
  for (int f = 0; f < 5; ++f) {
    const auto& [label, field] = per_bin[f];
    if (!binned[static_cast<std::size_t>(f)]) {
      add_array(image, label, field->data(), n, 1);
      continue;
    }
    for (std::size_t g = 0; g < bins.count(); ++g) {
      char name[64];
      std::snprintf(name, sizeof name, "%s_bin%03zu", label, g);
      add_array(image, name, field->data() + g * n, n, 1);
    }
  }
  if (materials.thermal) add_array(image, "temperature", materials.temperature.data(), n, 1);
  for (std::size_t g = 0; g < bins.count() && !m.bin_incident_radiation.empty(); ++g) {
    char label[64];
    std::snprintf(label, sizeof label, "incident_radiation_bin%03zu", g);
    add_array(image, label, m.bin_incident_radiation.data() + g * n, n, 1);
    std::snprintf(label, sizeof label, "energy_density_bin%03zu", g);
    add_array(image, label, m.bin_energy_density.data() + g * n, n, 1);
    if (m.bin_radiative_source.empty()) continue;
    std::snprintf(label, sizeof label, "radiative_source_bin%03zu", g);
    add_array(image, label, m.bin_radiative_source.data() + g * n, n, 1);
  }
  if (!m.radiative_source.empty())
    add_array(image, "radiative_source", m.radiative_source.data(), n, 1);

  for (const ExtraArray& a : extra) add_array(image, a.name.c_str(), a.values->data(), n, 1);

  vtkNew<vtkDoubleArray> time_value;
  time_value->SetName("TimeValue");
  time_value->InsertNextValue(time);
  image->GetFieldData()->AddArray(time_value);
  const UnitNames u = unit_names(units);
  vtkNew<vtkStringArray> unit_array;
  unit_array->SetName("units");
  for (const std::string& s :
       {"length: " + u.length, "incident_radiation: " + u.radiance_integrated,
        "energy_density: " + u.energy_density, "photon_density: " + u.photon_density,
        "vector_irradiance: " + u.radiance_integrated, "pressure_tensor: " + u.energy_density,
        "radiative_source: " + u.power_density +
            " (net power absorbed by the matter, sigma_a G - 4 pi S; -div F when steady)",
        "sigma_a: " + u.inverse_length, "sigma_s: " + u.inverse_length,
        "sigma_t: " + u.inverse_length, std::string("eta: dimensionless"),
        "emission: " + u.radiance_integrated + " per sr per " + u.length +
            " (bin-integrated, radiance form)",
        std::string(units == Units::si ? "temperature: K" : "temperature: energy (k = 1)") +
            " (NaN where a cell does not emit)",
        std::string(
            "*_binNNN: the field in frequency bin NNN (frequency_edges, frequency_centers)")})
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
  return image;
}

void write_image(vtkImageData* image, const std::filesystem::path& path) {
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->WriteToOutputStringOn();
  writer->SetInputData(image);
  writer->SetDataModeToBinary();
  if (writer->Write() != 1)
    throw std::runtime_error("cannot write " + path.string() + ": VTK could not encode it");
  write_file_atomically(path, writer->GetOutputString());
}

}  // namespace

std::string level_file(const std::string& name, int step, const char* extension) {
  char file[512];
  std::snprintf(file, sizeof file, "%s_%04d.%s", name.c_str(), step, extension);
  return file;
}

std::filesystem::path write_vti(const std::filesystem::path& dir, const std::string& name, int step,
                                double time, const mesh::StructuredGrid& grid,
                                const MomentFields& m, const MaterialFields& materials,
                                const FrequencyBins& bins, Units units,
                                const std::vector<ExtraArray>& extra) {
  const std::filesystem::path path = dir / level_file(name, step, "vti");
  write_image(image_of(time, grid, {0, 0, 0}, m, materials, binned_fields(materials, bins), bins,
                       units, extra),
              path);
  return path;
}

std::string piece_file(const std::string& name, int step, int rank) {
  char file[512];
  std::snprintf(file, sizeof file, "%s_%04d_p%04d.vti", name.c_str(), step, rank);
  return file;
}

PieceFile write_vti_piece(const std::filesystem::path& dir, const std::string& name, int step,
                          int rank, double time, const mesh::StructuredGrid& grid,
                          const std::array<std::size_t, 3>& first, const MomentFields& moments,
                          const MaterialFields& materials, const BinnedFields& binned,
                          const FrequencyBins& bins, Units units) {
  PieceFile piece{piece_file(name, step, rank), {}};
  const auto image = image_of(time, grid, first, moments, materials, binned, bins, units, {});
  vtkCellData* cells = image->GetCellData();
  for (int i = 0; i < cells->GetNumberOfArrays(); ++i) {
    vtkDataArray* a = cells->GetArray(i);
    CellArray info{a->GetName(), {}};
    for (int c = 0; c < a->GetNumberOfComponents() && a->GetNumberOfComponents() > 1; ++c)
      info.components.push_back(a->GetComponentName(c) ? a->GetComponentName(c)
                                                       : std::to_string(c));
    piece.arrays.push_back(std::move(info));
  }
  write_image(image, dir / piece.file);
  return piece;
}

namespace {

/// A string as XML attribute text. Problem names are plain file stems already (the
/// deck reader refuses the rest); this keeps the file well formed whatever it is given.
std::string xml_attribute(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

void write_pvd(const std::filesystem::path& dir, const std::string& name,
               const std::vector<std::pair<double, std::string>>& steps) {
  std::ostringstream out;
  {
    out << "<?xml version=\"1.0\"?>\n"
        << kPvdMark
        << "\n<VTKFile type=\"Collection\" version=\"0.1\" "
           "byte_order=\"LittleEndian\">\n"
           "  <Collection>\n";
    for (const auto& [t, f] : steps) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", t);
      out << "    <DataSet timestep=\"" << buf << "\" group=\"\" part=\"0\" file=\""
          << xml_attribute(f) << "\"/>\n";
    }
    out << "  </Collection>\n</VTKFile>\n";
  }
  write_file_atomically(dir / (name + ".pvd"), out.str());
}

std::filesystem::path write_pvti(const std::filesystem::path& dir, const std::string& name,
                                 int step, const mesh::StructuredGrid& whole,
                                 const std::vector<PieceExtent>& pieces,
                                 const std::vector<CellArray>& arrays) {
  const auto extent = [](const std::array<std::size_t, 3>& first,
                         const std::array<std::size_t, 3>& count) {
    std::ostringstream e;
    for (int a = 0; a < 3; ++a) e << (a ? " " : "") << first[a] << " " << first[a] + count[a];
    return e.str();
  };
  std::ostringstream out;
  out.precision(17);
  out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PImageData\" version=\"1.0\" "
         "byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n  <PImageData WholeExtent=\""
      << extent({0, 0, 0}, whole.cell_counts()) << "\" GhostLevel=\"0\" Origin=\"" << whole.lower(0)
      << " " << whole.lower(1) << " " << whole.lower(2) << "\" Spacing=\"" << whole.spacing(0)
      << " " << whole.spacing(1) << " " << whole.spacing(2)
      << "\" Direction=\"1 0 0 0 1 0 0 0 1\">\n    <PCellData>\n";
  for (const CellArray& a : arrays) {
    out << "      <PDataArray type=\"Float64\" Name=\"" << xml_attribute(a.name)
        << "\" NumberOfComponents=\"" << std::max<std::size_t>(1, a.components.size()) << "\"";
    for (std::size_t c = 0; c < a.components.size(); ++c)
      out << " ComponentName" << c << "=\"" << xml_attribute(a.components[c]) << "\"";
    out << "/>\n";
  }
  out << "    </PCellData>\n";
  for (const PieceExtent& p : pieces)
    out << "    <Piece Extent=\"" << extent(p.first, p.count) << "\" Source=\""
        << xml_attribute(p.file) << "\"/>\n";
  out << "  </PImageData>\n</VTKFile>\n";
  const std::filesystem::path path = dir / level_file(name, step, "pvti");
  write_file_atomically(path, out.str());
  return path;
}

}  // namespace ordinate::io
