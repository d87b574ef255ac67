#pragma once
// The only code that knows TOML: reads a deck (plus --set overrides) into a Scene.

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "solver/problem/scene.hpp"

namespace ordinate::io {

/// A deck problem, already formatted as "FILE:LINE: key 'a.b': message".
class DeckError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses and validates `path`. Each override is "dotted.key=toml_value" and replaces or
/// adds that key before validation. Throws DeckError on the first problem found.
Scene read_deck(const std::string& path, const std::vector<std::string>& overrides = {});

/// The same for a deck's text as if it were the file `path` (messages name it; images
/// resolve beside it): the fuzz target reads mutated decks this way without writing them.
Scene read_deck_text(std::string_view text, const std::string& path,
                     const std::vector<std::string>& overrides = {});

}  // namespace ordinate::io
