#pragma once
// What built this program: the project version and the git commit of its sources.

namespace ordinate {

/// The git commit the sources were built from ("-dirty" with uncommitted changes,
/// "unknown" outside a git checkout); cmake/build_id.cmake writes it on every build.
const char* build_commit();

}  // namespace ordinate
