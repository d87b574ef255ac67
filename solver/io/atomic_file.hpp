#pragma once
// Writing an output file so that it is either whole under its final name or absent.

#include <filesystem>
#include <string_view>

namespace ordinate::io {

/// Writes `contents` to a temporary file created exclusively beside `file` (mkstemp: a
/// unique name, O_EXCL, so a planted file or symlink cannot redirect the write), checks
/// every write and the close, then renames it to `file`. On any failure the temporary
/// is removed and std::runtime_error names the file and the reason (a full disk, say).
void write_file_atomically(const std::filesystem::path& file, std::string_view contents);

}  // namespace ordinate::io
