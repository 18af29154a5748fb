#pragma once
/// \file flags.hpp
/// The integer flags of the command line, parsed strictly here rather than by CLI11
/// (whose integral conversion clamps out-of-range values and accepts oddities such as a
/// sign on an unsigned value).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "io/json_reader.hpp"  // InputError

namespace platalign::cli {

/// `text` as a decimal integer in [lo, hi]: one or more digits and nothing else (no
/// sign, space, exponent, fraction or hex). Anything else is bad input naming the flag:
/// "FLAG: expected an integer in [lo, hi], got 'TEXT'".
inline std::uint64_t parse_flag_integer(const std::string& flag, const std::string& text,
                                        std::uint64_t lo, std::uint64_t hi) {
  const auto bad = [&](const char* what) {
    return InputError(flag + ": expected an integer in [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "], got '" + text + "'" + what);
  };
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) throw bad("");
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t v = 0;
  for (const char ch : text) {
    const auto digit = static_cast<std::uint64_t>(ch - '0');
    if (v > (kMax - digit) / 10) throw bad(" (out of range)");
    v = v * 10 + digit;
  }
  if (v < lo || v > hi) throw bad(" (out of range)");
  return v;
}

/// Declare an integer flag whose value lands in `target` (empty: not given), in [lo, hi].
/// The value is checked while the command line is parsed: a bad one throws InputError.
/// hi must fit in T.
template <class T>
CLI::Option* add_integer_flag(CLI::App* sub, const std::string& flag, std::optional<T>& target,
                              std::uint64_t lo, std::uint64_t hi, const std::string& help) {
  return sub
      ->add_option_function<std::string>(
          flag,
          [&target, flag, lo, hi](const std::string& text) {
            target = static_cast<T>(parse_flag_integer(flag, text, lo, hi));
          },
          help + " [" + std::to_string(lo) + ", " + std::to_string(hi) + "]")
      ->type_name("N");
}

}  // namespace platalign::cli
