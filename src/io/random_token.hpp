#pragma once
/// \file random_token.hpp
/// Random hex names for temporaries and staging folders: unique across processes, PID
/// namespaces and containers (a pid and a counter repeat: pid 1, counter 0 in every container).
#include <cstddef>
#include <string>

namespace platalign {

/// `hex_chars` (even) lower-case hex digits from getrandom(2). Throws OutputError
/// (io/publish.hpp) when no random bytes can be drawn.
std::string random_token(std::size_t hex_chars = 16);

}  // namespace platalign
