#pragma once
/// \file format.hpp
/// The one number formatter of printed output (HTML and Markdown pages, CLI summaries,
/// error messages).
#include <string>

namespace platalign {

/// `sig` significant digits (printf %g); "n/a" for a non-finite value.
std::string format_number(double v, int sig = 4);

}  // namespace platalign
