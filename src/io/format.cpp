#include "io/format.hpp"

#include <cmath>
#include <cstdio>

namespace platalign {

std::string format_number(double v, int sig) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", sig, v);
  return buf;
}

}  // namespace platalign
