#pragma once
// Numbers in messages and reports: three significant digits, as a reader compares them.

#include <cstdio>
#include <string>

namespace ordinate {

inline std::string three_digits(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace ordinate
