// The .vti written is read back with VTK's own reader and matches memory.
#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFieldData.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkStringArray.h>
#include <vtkXMLImageDataReader.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "solver/io/vtk_writer.hpp"
#include "tests/support/deck_runner.hpp"

using namespace ordinate;

TEST(VtkOutput, WrittenArraysReadBackIdentically) {
  const auto run = ordinate::testing::run_deck_text(R"TOML(
[problem]
units = "si"
[grid]
cells = [5, 4, 3]
lower = [0, 0, 0]
upper = [1, 1, 1]
[angles]
n_mu = 4
n_phi = 4
[frequency]
edges = [1e14, 2e14, 4e14]
[[region]]
sigma_a = "1 + x"
sigma_s = 0.5
source = "1e-10 * (1 + y)"
[output]
per_bin = true
)TOML");
  const auto dir = std::filesystem::temp_directory_path() / "ordinate_vtk_test";
  std::filesystem::create_directories(dir);
  const auto vti = io::write_vti(dir, "case", 0, 0.0, run.sim->grid(), run.moments,
                                 run.sim->materials(), run.sim->bins(), Units::si);
  io::write_pvd(dir, "case", {{0.0, vti.filename().string()}});

  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(vti.string().c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  int dims[3];
  image->GetDimensions(dims);
  EXPECT_EQ(dims[0], 6);
  EXPECT_EQ(dims[1], 5);
  EXPECT_EQ(dims[2], 4);
  const std::size_t n = run.sim->grid().cell_count();
  auto check = [&](const char* name, const std::vector<double>& values, int components) {
    vtkDataArray* a = image->GetCellData()->GetArray(name);
    ASSERT_NE(a, nullptr) << name;
    ASSERT_EQ(a->GetNumberOfComponents(), components) << name;
    ASSERT_EQ(static_cast<std::size_t>(a->GetNumberOfTuples()), n) << name;
    for (std::size_t c = 0; c < n; ++c)
      for (int k = 0; k < components; ++k)
        EXPECT_EQ(a->GetComponent(static_cast<vtkIdType>(c), k), values[c * components + k])
            << name;
  };
  check("incident_radiation", run.moments.incident_radiation, 1);
  check("energy_density", run.moments.energy_density, 1);
  check("photon_density", run.moments.photon_density, 1);
  check("vector_irradiance", run.moments.irradiance, 3);
  check("pressure_tensor", run.moments.pressure, 9);
  check("incident_radiation_bin001",
        std::vector<double>(run.moments.bin_incident_radiation.begin() + n,
                            run.moments.bin_incident_radiation.end()),
        1);
  EXPECT_STREQ(image->GetCellData()->GetArray("pressure_tensor")->GetComponentName(5), "YZ");
  EXPECT_NE(image->GetCellData()->GetArray("sigma_t"), nullptr);
  EXPECT_NE(image->GetCellData()->GetArray("eta"), nullptr);
  ASSERT_NE(image->GetFieldData()->GetArray("TimeValue"), nullptr);
  EXPECT_EQ(image->GetFieldData()->GetArray("TimeValue")->GetComponent(0, 0), 0.0);
  auto* units = vtkStringArray::SafeDownCast(image->GetFieldData()->GetAbstractArray("units"));
  ASSERT_NE(units, nullptr);
  EXPECT_EQ(units->GetValue(1), "incident_radiation: W m^-2");

  std::stringstream pvd;
  pvd << std::ifstream(dir / "case.pvd").rdbuf();
  EXPECT_NE(pvd.str().find("timestep=\"0\" group=\"\" part=\"0\" file=\"case_0000.vti\""),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "case.pvd.tmp"));
  std::filesystem::remove_all(dir);
}

TEST(VtkOutput, CollectionEscapesTheFileNamesItLists) {
  // The deck reader only lets plain names through; the writer stays well formed anyway.
  const auto dir = std::filesystem::temp_directory_path() / "ordinate_pvd_escape";
  std::filesystem::create_directories(dir);
  io::write_pvd(dir, "case", {{0.0, "a&b\"<c>'.vti"}});
  std::ifstream in(dir / "case.pvd");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("file=\"a&amp;b&quot;&lt;c&gt;&apos;.vti\""), std::string::npos) << text;
  std::filesystem::remove_all(dir);
}

TEST(VtkOutput, TwoDRunsAreOneCellThickAndFrequencyDependentFieldsArePerBin) {
  // A 2D run: one cell of unit thickness in z, so that a z-normal slice cuts its cells.
  // sigma_a depends on nu, so it is written per bin; sigma_s does not, so it is one array.
  const auto run = ordinate::testing::run_deck_text(R"TOML(
[grid]
cells = [4, 3]
lower = [0, 0]
upper = [2, 1]
[angles]
n_mu = 2
n_phi = 4
[frequency]
edges = [1.0, 2.0, 4.0]
[[region]]
sigma_a = "1 + nu"
sigma_s = 0.5
temperature = "1 + x"
)TOML");
  const auto dir = std::filesystem::temp_directory_path() / "ordinate_vtk_test_2d";
  std::filesystem::create_directories(dir);
  const auto vti = io::write_vti(dir, "flat", 0, 0.0, run.sim->grid(), run.moments,
                                 run.sim->materials(), run.sim->bins(), Units::natural);
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(vti.string().c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  int dims[3];
  image->GetDimensions(dims);
  EXPECT_EQ(dims[0], 5);
  EXPECT_EQ(dims[1], 4);
  EXPECT_EQ(dims[2], 2);
  double bounds[6];
  image->GetBounds(bounds);
  EXPECT_EQ(bounds[4], 0.0);
  EXPECT_EQ(bounds[5], 1.0);
  vtkCellData* cells = image->GetCellData();
  EXPECT_EQ(cells->GetArray("sigma_a"), nullptr);  // never one bin's values under an unbinned name
  ASSERT_NE(cells->GetArray("sigma_a_bin000"), nullptr);
  ASSERT_NE(cells->GetArray("sigma_a_bin001"), nullptr);
  const double nu0 = 1.5, nu1 = 3.0;  // bin centres
  EXPECT_NEAR(cells->GetArray("sigma_a_bin000")->GetComponent(0, 0), 1.0 + nu0, 1e-12);
  EXPECT_NEAR(cells->GetArray("sigma_a_bin001")->GetComponent(0, 0), 1.0 + nu1, 1e-12);
  EXPECT_NEAR(cells->GetArray("sigma_t_bin001")->GetComponent(0, 0), 1.5 + nu1, 1e-12);
  ASSERT_NE(cells->GetArray("sigma_s"), nullptr);
  EXPECT_EQ(cells->GetArray("sigma_s_bin000"), nullptr);
  ASSERT_NE(cells->GetArray("temperature"), nullptr);
  EXPECT_NEAR(cells->GetArray("temperature")->GetComponent(0, 0), 1.25,
              1e-12);  // x = 0.25 at the first centre
  ASSERT_NE(cells->GetArray("emission_bin001"), nullptr);
  auto* centers =
      vtkDoubleArray::SafeDownCast(image->GetFieldData()->GetArray("frequency_centers"));
  ASSERT_NE(centers, nullptr);
  ASSERT_EQ(centers->GetNumberOfTuples(), 2);
  EXPECT_EQ(centers->GetValue(0), nu0);
  EXPECT_EQ(centers->GetValue(1), nu1);
  std::filesystem::remove_all(dir);
}
