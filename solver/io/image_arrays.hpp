#pragma once
// The data arrays of a .vti field image, checked before VTK's reader sees them.
//
// An ASCII array must hold as many values as its extent needs (VTK's reader runs past
// the end of one that holds fewer).
// VTK trusts the sizes a file states: the byte count before an uncompressed array, and
// the block count, block size and compressed sizes before a zlib-compressed one. It
// allocates and loops by them, so one edited header word makes a tiny file claim 2^32
// blocks (minutes of work and gigabytes) or read past its end. Here every binary array
// (inline base64, or appended raw or base64) must state exactly the bytes its piece's
// extent needs, and its compressed blocks must lie within the file.

#include <filesystem>
#include <string>

namespace ordinate::io {

/// Why the data arrays of `path` cannot be read safely (empty: they can, or it has none).
/// Each reason names the file and the array.
std::string data_array_problem(const std::filesystem::path& path);

}  // namespace ordinate::io
