#include "solver/io/image_arrays.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <vector>

namespace ordinate::io {

namespace {

/// The value of attribute `name` in the XML tag `tag` (none: absent).
std::optional<std::string> attribute(const std::string& tag, const std::string& name) {
  const std::size_t at = tag.find(" " + name + "=\"");
  if (at == std::string::npos) return std::nullopt;
  const std::size_t from = at + name.size() + 3, to = tag.find('"', from);
  if (to == std::string::npos) return std::nullopt;
  return tag.substr(from, to - from);
}

std::size_t type_size(const std::string& type) {
  for (const auto& [name, size] : {std::pair<const char*, std::size_t>{"Float64", 8},
                                   {"Float32", 4},
                                   {"Int64", 8},
                                   {"UInt64", 8},
                                   {"Int32", 4},
                                   {"UInt32", 4},
                                   {"Int16", 2},
                                   {"UInt16", 2},
                                   {"Int8", 1},
                                   {"UInt8", 1}})
    if (type == name) return size;
  return 0;
}

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

/// Base64 text from `at`, skipping whitespace as VTK does, decoded in units of four
/// characters: `take` bytes of the unit sequence that starts `skip` units in (a
/// separately encoded header is whole units). Empty when the text ends or is not base64.
std::optional<std::string> base64_bytes(const std::string& text, std::size_t at, std::size_t skip,
                                        std::size_t take) {
  std::string out;
  std::size_t units = 0;
  char unit[4];
  int filled = 0;
  for (std::size_t i = at; i < text.size() && out.size() < take; ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    if (c != '=' && base64_value(c) < 0) return std::nullopt;
    unit[filled++] = c;
    if (filled < 4) continue;
    filled = 0;
    if (units++ < skip) continue;
    const int a = base64_value(unit[0]), b = base64_value(unit[1]);
    if (a < 0 || b < 0) return std::nullopt;
    out.push_back(static_cast<char>((a << 2) | (b >> 4)));
    if (unit[2] == '=') continue;
    const int c2 = base64_value(unit[2]);
    out.push_back(static_cast<char>(((b & 15) << 4) | (c2 >> 2)));
    if (unit[3] == '=') continue;
    out.push_back(static_cast<char>(((c2 & 3) << 6) | base64_value(unit[3])));
  }
  if (out.size() < take) return std::nullopt;
  out.resize(take);
  return out;
}

/// Where one array's bytes come from: raw bytes of the file, or base64 text.
struct Source {
  const std::string* file;
  std::size_t at;  // first byte (raw) or character (base64)
  bool base64;
  /// `n` bytes from `offset` bytes in (raw); for base64, `n` bytes of the encoded unit
  /// sequence that starts `units` four-character units in.
  std::optional<std::string> bytes(std::size_t offset, std::size_t units, std::size_t n) const {
    if (base64) return base64_bytes(*file, at, units, n);
    if (at + offset > file->size() || n > file->size() - at - offset) return std::nullopt;
    return file->substr(at + offset, n);
  }
};

/// Word i of `size` bytes in the file's byte order.
std::uint64_t word(const std::string& bytes, std::size_t i, std::size_t size, bool big_endian) {
  std::uint64_t v = 0;
  for (std::size_t b = 0; b < size; ++b) {
    const auto byte = static_cast<unsigned char>(bytes[i * size + (big_endian ? b : size - 1 - b)]);
    v = (v << 8) | byte;
  }
  return v;
}

/// What the file's header says about its binary arrays.
struct Layout {
  std::size_t header;  // bytes per header word: 4 (UInt32) or 8 (UInt64)
  bool big_endian;
  bool compressed;
  bool zlib;  // the compressor's worst case is known: zlib's
};

/// The problem with one binary array of `expected` bytes, or empty.
std::string array_problem(const Source& source, const Layout& layout, std::uint64_t expected,
                          const std::string& name) {
  const std::string where = "data array '" + name + "'";
  const std::size_t header = layout.header;
  const auto word = [&](const std::string& bytes, std::size_t i, std::size_t size) {
    return ::ordinate::io::word(bytes, i, size, layout.big_endian);
  };
  if (!layout.compressed) {
    const auto head = source.bytes(0, 0, header);
    if (!head) return where + " ends before its size";
    const std::uint64_t stated = word(*head, 0, header);
    if (stated != expected)
      return where + " states " + std::to_string(stated) + " bytes where its extent needs " +
             std::to_string(expected);
    // The data must be there: raw bytes within the file, or enough base64 text.
    if (!source.bytes(0, 0, static_cast<std::size_t>(header + expected)))
      return where + " ends before its " + std::to_string(expected) + " bytes";
    return "";
  }
  const auto first = source.bytes(0, 0, 3 * header);
  if (!first) return where + " ends before its compression header";
  const std::uint64_t blocks = word(*first, 0, header), block = word(*first, 1, header),
                      last = word(*first, 2, header);
  if (expected == 0) return blocks == 0 ? "" : where + " holds blocks where its extent is empty";
  if (block == 0 || blocks == 0 || blocks > expected || (blocks - 1) > expected / block ||
      last > block)
    return where + " has an impossible compression header (" + std::to_string(blocks) +
           " blocks of " + std::to_string(block) + " bytes)";
  const std::uint64_t total = (blocks - 1) * block + (last == 0 ? block : last);
  if (total != expected)
    return where + " holds " + std::to_string(total) + " bytes where its extent needs " +
           std::to_string(expected);
  const std::size_t header_bytes = static_cast<std::size_t>((3 + blocks) * header);
  if (header_bytes > source.file->size()) return where + " states more blocks than the file holds";
  const auto full = source.bytes(0, 0, header_bytes);
  if (!full) return where + " ends before its compression header";
  std::uint64_t compressed_total = 0;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t size = word(*full, static_cast<std::size_t>(3 + b), header);
    // zlib's worst case stores a block in slightly more than its own size (other
    // compressors' blocks are bounded by the file below).
    if (layout.zlib && size > block + block / 1000 + 64)
      return where + " states a compressed block larger than zlib can make";
    compressed_total += size;
  }
  if (compressed_total > source.file->size())
    return where + " states more compressed bytes than the file holds";
  if (source.base64) {
    // The data's base64 units follow the header's, each encoded on its own.
    const std::size_t header_units = (header_bytes + 2) / 3;
    if (!source.bytes(0, header_units, static_cast<std::size_t>(compressed_total)))
      return where + " ends before its compressed blocks";
  } else if (!source.bytes(header_bytes, 0, static_cast<std::size_t>(compressed_total))) {
    return where + " ends before its compressed blocks";
  }
  return "";
}

/// Points (or cells) of the <Piece Extent="..."> tag before `at`, or none if malformed.
std::optional<std::uint64_t> piece_count(const std::string& text, std::size_t at, bool cells) {
  const std::size_t piece = text.rfind("<Piece", at);
  if (piece == std::string::npos) return std::nullopt;
  const auto extent = attribute(text.substr(piece, text.find('>', piece) - piece), "Extent");
  if (!extent) return std::nullopt;
  std::istringstream in(*extent);
  std::uint64_t count = 1;
  for (int a = 0; a < 3; ++a) {
    long long lo = 0, hi = 0;
    if (!(in >> lo >> hi) || hi < lo || hi - lo > 100000000) return std::nullopt;
    const auto n = static_cast<std::uint64_t>(hi - lo);
    count *= cells ? (n > 0 ? n : 1) : n + 1;
    if (count > 100000000ull) return std::nullopt;
  }
  return count;
}

}  // namespace

std::string data_array_problem(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string file = path.string() + ": ";
  const std::size_t root = text.find("<VTKFile");
  if (root == std::string::npos) return "";  // the header check says what it is not
  const std::string root_tag = text.substr(root, text.find('>', root) - root);
  const std::string compressor = attribute(root_tag, "compressor").value_or("");
  const Layout layout{attribute(root_tag, "header_type").value_or("UInt32") == "UInt64" ? 8u : 4u,
                      attribute(root_tag, "byte_order").value_or("") == "BigEndian",
                      !compressor.empty(), compressor == "vtkZLibDataCompressor"};
  // Appended data start after the underscore that follows <AppendedData ...>.
  const std::size_t appended = text.find("<AppendedData");
  std::optional<Source> appended_source;
  if (appended != std::string::npos) {
    const std::size_t tag_end = text.find('>', appended);
    const std::size_t underscore = text.find('_', tag_end);
    if (tag_end == std::string::npos || underscore == std::string::npos)
      return file + "its appended data has no start ('_')";
    const std::string tag = text.substr(appended, tag_end - appended);
    appended_source =
        Source{&text, underscore + 1, attribute(tag, "encoding").value_or("") != "raw"};
  }
  const std::size_t end_of_arrays = appended == std::string::npos ? text.size() : appended;
  for (std::size_t at = text.find("<DataArray"); at != std::string::npos && at < end_of_arrays;
       at = text.find("<DataArray", at + 1)) {
    const std::size_t tag_end = text.find('>', at);
    if (tag_end == std::string::npos) return file + "a data array's tag does not end";
    const std::string tag = text.substr(at, tag_end - at);
    const std::string format = attribute(tag, "format").value_or("ascii");
    // A point, cell or field array, by the section it sits in: the first two count by
    // their piece's extent, field data (times, units) by NumberOfTuples.
    const std::size_t cells = text.rfind("<CellData", at), points = text.rfind("<PointData", at),
                      field = text.rfind("<FieldData", at);
    const auto after = [](std::size_t p) { return p == std::string::npos ? 0 : p + 1; };
    const std::size_t section = std::max({after(cells), after(points), after(field)});
    if (section == 0) continue;  // outside every section: VTK does not read it
    const std::string name = attribute(tag, "Name").value_or("?");
    const std::string type = attribute(tag, "type").value_or("");
    if (type == "String") continue;  // names and units: no fixed size per tuple
    const std::size_t size = type_size(type);
    if (size == 0) return file + "data array '" + name + "' has an unknown type";
    std::optional<std::uint64_t> count;
    if (section == after(field)) {
      const std::string tuples = attribute(tag, "NumberOfTuples").value_or("");
      char* end = nullptr;
      const unsigned long long n = std::strtoull(tuples.c_str(), &end, 10);
      if (!tuples.empty() && *end == '\0' && n <= 100000000ull) count = n;
    } else {
      count = piece_count(text, at, section == after(cells));
    }
    if (!count) return file + "data array '" + name + "': its extent or tuple count is malformed";
    const std::string components_text = attribute(tag, "NumberOfComponents").value_or("1");
    char* stop = nullptr;
    const unsigned long long components = std::strtoull(components_text.c_str(), &stop, 10);
    if (stop == components_text.c_str() || *stop != '\0' || components == 0 || components > 4096)
      return file + "data array '" + name + "' has a bad NumberOfComponents";
    if (static_cast<double>(*count) * static_cast<double>(components) > 1e9)
      return file + "data array '" + name + "' is larger than any field image may be";
    if (format == "ascii") {
      // VTK's reader runs past the end of an ASCII array that holds fewer values.
      const std::size_t end = text.find("</DataArray>", tag_end);
      std::istringstream values(text.substr(tag_end + 1, end - tag_end - 1));
      std::uint64_t n = 0;
      for (std::string w; values >> w;) ++n;
      if (n != *count * components)
        return file + "an ASCII data array holds " + std::to_string(n) +
               " values where its extent needs " + std::to_string(*count * components);
      continue;
    }
    const std::uint64_t expected = *count * components * size;
    std::string problem;
    if (format == "binary") {
      problem = array_problem(Source{&text, tag_end + 1, true}, layout, expected, name);
    } else if (format == "appended") {
      if (!appended_source) return file + "data array '" + name + "' is appended, but no data is";
      const std::string offset_text = attribute(tag, "offset").value_or("");
      const unsigned long long offset = std::strtoull(offset_text.c_str(), &stop, 10);
      if (offset_text.empty() || *stop != '\0' || offset > text.size())
        return file + "data array '" + name + "' has a bad offset";
      Source source = *appended_source;
      source.at += static_cast<std::size_t>(offset);
      problem = array_problem(source, layout, expected, name);
    } else {
      return file + "data array '" + name + "' has an unknown format '" + format + "'";
    }
    if (!problem.empty()) return file + problem;
  }
  return "";
}

}  // namespace ordinate::io
