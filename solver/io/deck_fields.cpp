#include <muParser.h>
#include <vtkCallbackCommand.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkDataArraySelection.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkXMLImageDataReader.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>

#include "solver/io/deck_table.hpp"
#include "solver/io/image_arrays.hpp"

// Field values of a deck: numbers, expressions (muparser) and images (VTK .vti).

namespace ordinate::io::deck {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

const toml::table& subtable(const toml::table& root, const std::string& name,
                            const DeckContext& file) {
  static const toml::table empty;
  const toml::node* n = root.get(name);
  if (!n) return empty;
  if (auto t = n->as_table()) return *t;
  throw DeckError(file.where(n->source(), name) + ": key '" + name + "': expected a table [" +
                  name + "]");
}

/// Checks that an expression compiles and evaluates with the variables a field may use
/// (x, y, z, nu and `extra`); returns the variables it uses.
std::set<std::string> check_expression(const std::string& expr, const TableReader& r,
                                       const toml::node& n, const std::string& key,
                                       const std::vector<std::string>& extra) {
  std::vector<std::string> names{"x", "y", "z", "nu"};
  names.insert(names.end(), extra.begin(), extra.end());
  try {
    mu::Parser p;
    std::vector<double> vars(names.size(), 0.3);
    for (std::size_t i = 0; i < names.size(); ++i) p.DefineVar(names[i], &vars[i]);
    p.SetExpr(expr);
    (void)p.Eval();
    std::set<std::string> used;
    for (const auto& [name, ptr] : p.GetUsedVar()) used.insert(name);
    return used;
  } catch (const mu::Parser::exception_type& e) {
    std::string list;
    for (const auto& v : names) list += (list.empty() ? "" : ", ") + v;
    r.fail(n, key, "bad expression \"" + expr + "\": " + e.GetMsg() + " (variables: " + list + ")");
  }
}

/// The most points a field image may have: VTK allocates what the header claims before
/// it reads the data, so a tiny file claiming 10^12 points would exhaust the machine.
constexpr double kMaxImagePoints = 1e8;

/// The numbers of an attribute of the header's <ImageData> element (none: absent), each
/// parsed whole ("nan" is a number to strtod, and refused by the caller as not finite).
template <class Fail>
std::optional<std::vector<double>> image_attribute(const std::string& head, const std::string& name,
                                                   std::size_t count, const std::string& file,
                                                   Fail&& fail) {
  const std::size_t element = head.find("<ImageData");
  const std::size_t end = head.find('>', element);
  const std::size_t at = head.find(" " + name + "=\"", element);
  if (element == std::string::npos || at == std::string::npos || at > end) return std::nullopt;
  const std::size_t from = at + name.size() + 3, to = head.find('"', from);
  std::istringstream words(head.substr(from, to - from));
  std::vector<double> values;
  for (std::string w; words >> w;) {
    char* stop = nullptr;
    const double v = std::strtod(w.c_str(), &stop);
    if (stop != w.c_str() + w.size()) fail(file + ": " + name + " holds '" + w + "', not a number");
    values.push_back(v);
  }
  if (values.size() != count)
    fail(file + ": " + name + " must hold " + std::to_string(count) + " numbers");
  return values;
}

/// Origin and Spacing finite (Spacing > 0) and Direction the identity, read from the
/// header itself: VTK's reader takes "nan" spacing as 1 and ignores a rotation, so the
/// image would be sampled where it is not.
template <class Fail>
void check_image_geometry(const std::filesystem::path& path, const std::string& head, Fail&& fail) {
  const std::string file = path.string();
  if (const auto origin = image_attribute(head, "Origin", 3, file, fail))
    for (double v : *origin)
      if (!std::isfinite(v)) fail(file + ": Origin must be finite");
  if (const auto spacing = image_attribute(head, "Spacing", 3, file, fail))
    for (double v : *spacing)
      if (!std::isfinite(v) || !(v > 0.0)) fail(file + ": Spacing must be finite and > 0");
  if (const auto direction = image_attribute(head, "Direction", 9, file, fail))
    for (int i = 0; i < 9; ++i)
      if (std::abs((*direction)[static_cast<std::size_t>(i)] - (i % 4 == 0 ? 1.0 : 0.0)) > 1e-12)
        fail(file +
             ": a rotated image (Direction not the identity) is not supported: "
             "resample it onto the axes");
}

/// Reads the image's WholeExtent from its XML header and refuses one that is malformed
/// or larger than kMaxImagePoints, and its geometry, ASCII and binary arrays, before VTK sees the
/// file.
template <class Fail>
void check_image_header(const std::filesystem::path& path, Fail&& fail) {
  std::ifstream in(path, std::ios::binary);
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const std::size_t at = head.find("WholeExtent=\"");
  if (head.find("ImageData") == std::string::npos || at == std::string::npos)
    fail(path.string() + " is not a VTK ImageData (.vti) file: no WholeExtent in its header");
  std::istringstream extent(head.substr(at + 13, head.find('"', at + 13) - at - 13));
  double points = 1.0;
  for (int a = 0; a < 3; ++a) {
    long long lo = 0, hi = 0;
    if (!(extent >> lo >> hi) || hi < lo)
      fail(path.string() + ": malformed WholeExtent in its header");
    points *= static_cast<double>(hi - lo) + 1.0;
  }
  if (points > kMaxImagePoints)
    fail(path.string() + ": its header claims " + std::to_string(points) +
         " points, more than the limit of " +
         std::to_string(static_cast<long long>(kMaxImagePoints)));
  check_image_geometry(path, head, fail);
  if (const std::string why = data_array_problem(path); !why.empty()) fail(why);
}

/// { vti = "file.vti", array = "name", sampling = "nearest" | "trilinear" }: an image's
/// cell data (sampled at cell centres) or point data, the path relative to the deck.
std::shared_ptr<const SampledField> sampled_field(const TableReader& r, const toml::table& t,
                                                  const std::string& key) {
  TableReader s(t, r.prefix() + key + ".", r.file());
  s.allow_only({"vti", "array", "sampling"});
  const std::string file = s.string("vti", "");
  if (file.empty()) s.fail_table("missing key 'vti' (the image file)");
  const std::string name = s.string("array", "eta");
  const bool trilinear = s.choice("sampling", "trilinear", {"nearest", "trilinear"}) == "trilinear";
  // Resolved relative to the deck. An image outside the deck's directory gets one message
  // for every way it can fail, so that a deck from elsewhere cannot probe which files
  // exist on the machine; inside it, the message says exactly what is wrong.
  namespace fs = std::filesystem;
  std::error_code dir_error, path_error, ec;
  const fs::path deck_dir =
      fs::weakly_canonical(fs::absolute(fs::path(r.file().path)).parent_path(), dir_error);
  const fs::path path = fs::path(r.file().path).parent_path() / file;
  const fs::path resolved = fs::weakly_canonical(fs::absolute(path), path_error);
  const bool inside =
      !dir_error && !path_error &&
      std::mismatch(deck_dir.begin(), deck_dir.end(), resolved.begin(), resolved.end()).first ==
          deck_dir.end();
  auto fail_image = [&](const toml::node& at, const std::string& which, const std::string& why) {
    s.fail(
        at, which,
        inside
            ? why
            : "'" + file +
                  "' is outside the deck's directory and cannot be used as a field image (missing, "
                  "unreadable, not a regular file, or not a VTK ImageData within the limits); "
                  "images in the "
                  "deck's directory or below get a precise diagnosis");
  };
  const toml::node& vti = *s.get("vti");
  if (!fs::exists(path, ec)) fail_image(vti, "vti", "no such file: " + path.string());
  if (!fs::is_regular_file(path, ec))
    fail_image(vti, "vti",
               path.string() + " is not a regular file (a FIFO, device or directory is refused)");
  check_image_header(path, [&](const std::string& why) { fail_image(vti, "vti", why); });
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.string().c_str());
  // Only the named array is decoded: a compressed file's other arrays could each inflate
  // to the image's full size for nothing.
  reader->UpdateInformation();
  vtkDataArraySelection* cell_arrays = reader->GetCellDataArraySelection();
  vtkDataArraySelection* point_arrays = reader->GetPointDataArraySelection();
  const bool in_cells = cell_arrays->ArrayExists(name.c_str()) != 0;
  cell_arrays->DisableAllArrays();
  point_arrays->DisableAllArrays();
  (in_cells ? cell_arrays : point_arrays)->EnableArray(name.c_str());
  // VTK's reader reports a damaged array (a bad zlib block, short base64) as an error
  // event and carries on with what it has: that is a refusal here, not a field.
  bool error_seen = false;
  vtkNew<vtkCallbackCommand> on_error;
  on_error->SetClientData(&error_seen);
  on_error->SetCallback(
      [](vtkObject*, unsigned long, void* seen, void*) { *static_cast<bool*>(seen) = true; });
  reader->AddObserver(vtkCommand::ErrorEvent, on_error);
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  if (error_seen || !image || image->GetNumberOfPoints() == 0)
    fail_image(vti, "vti", "cannot read " + path.string() + " as image data (VTK's reader failed)");
  vtkDataArray* cells = image->GetCellData()->GetArray(name.c_str());
  vtkDataArray* points = cells ? nullptr : image->GetPointData()->GetArray(name.c_str());
  vtkDataArray* array = cells ? cells : points;
  if (!array || array->GetNumberOfComponents() != 1)
    fail_image(s.get("array") ? *s.get("array") : vti, "array",
               "no scalar array '" + name + "' in " + path.string());
  auto out = std::make_shared<SampledField>();
  int dims[3];
  double origin[3], spacing[3];
  image->GetDimensions(dims);
  image->GetOrigin(origin);
  image->GetSpacing(spacing);
  for (int a = 0; a < 3; ++a) {
    const int n = cells ? std::max(dims[a] - 1, 1) : dims[a];
    out->count[a] = static_cast<std::size_t>(n);
    out->spacing[a] = spacing[a];
    out->first[a] = origin[a] + (cells && dims[a] > 1 ? 0.5 * spacing[a] : 0.0);
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(origin[a]) || !std::isfinite(spacing[a]) || !(spacing[a] > 0.0))
      fail_image(vti, "vti", path.string() + ": origin and spacing must be finite, spacing > 0");
  out->trilinear = trilinear;
  for (vtkIdType i = 0; i < array->GetNumberOfTuples(); ++i) {
    out->values.push_back(array->GetComponent(i, 0));
    if (!std::isfinite(out->values.back()))
      fail_image(vti, "vti",
                 path.string() + ": array '" + name + "' holds a value that is not finite");
  }
  return out;
}

FieldSpec field(const TableReader& r, const std::string& key, const std::string& origin,
                const std::vector<std::string>& extra) {
  const toml::node& n = *r.get(key);
  FieldSpec f;
  f.origin = r.file().where(n.source(), r.prefix() + key) + " (" + origin + ", " + key + ")";
  if (auto t = n.as_table()) {
    f.sampled = sampled_field(r, *t, key);
    return f;
  }
  if (auto s = n.as_string()) {
    f.expression = s->get();
    const auto used = check_expression(f.expression, r, n, key, extra);
    f.directional = std::any_of(kDirection.begin(), kDirection.end(),
                                [&](const std::string& v) { return used.count(v); });
    f.time_dependent = used.count("t") > 0;
    f.frequency_dependent = used.count("nu") > 0;
  } else {
    f.constant = r.number(n, key);
    if (!std::isfinite(f.constant)) r.fail(n, key, "must be finite");
  }
  return f;
}

}  // namespace ordinate::io::deck
