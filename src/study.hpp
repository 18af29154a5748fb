#pragma once
/// \file study.hpp
/// A design study (schema "platalign-study/1", docs/study-schema.md): a base case, optional
/// overrides and one or more axes, each a case key (JSON pointer) with a list of values or
/// a linear/log range, combined as a grid (cartesian product) or zipped. Every point's
/// case is the base case document with the overrides merged on and the axis values set at
/// their pointers, then parsed by the one case loader (parse_case), so every range check
/// applies. A mistake in the study file itself is bad input (InputError naming the study
/// file and the JSON pointer, CLI exit 2); a point whose case the loader refuses at its
/// value is a failed point of the sweep (sweep.hpp), not an input error.
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/json_reader.hpp"

namespace platalign {

/// The schema name of a study file.
inline constexpr const char* kStudySchema = "platalign-study/1";
/// The most points a study may have (a grid grows as the product of its axes).
inline constexpr std::size_t kMaxStudyPoints = 10000;

/// How an axis's values were given.
enum class AxisSpacing { kList, kLinear, kLog };
const char* to_string(AxisSpacing s);

struct StudyAxis {
  std::string key;      ///< the case key, a JSON pointer, e.g. /site/latitude_deg
  std::string pointer;  ///< where the axis is in the study file, e.g. /axes/0
  std::vector<nlohmann::json> values;
  AxisSpacing spacing = AxisSpacing::kList;
  bool numeric = true;                    ///< every value is a number (plotted on a numeric x axis)
  std::string label;                      ///< for plots; default: the key
  std::string unit;                       ///< for plots; may be empty
  std::vector<std::string> value_labels;  ///< one per value (given, or the value as text)
};

struct Study {
  std::string file;  ///< the study file as named
  std::string name;  ///< names the output folder (one safe path component)
  std::string description;
  std::string base_case;                 ///< as written in the file (relative to the study file)
  std::filesystem::path base_case_path;  ///< resolved
  nlohmann::json overrides = nlohmann::json::object();
  /// The base case file with the overrides merged on (the document every point starts from).
  nlohmann::json base_doc;
  std::string base_case_name;  ///< /name of the base case
  nlohmann::json base_echo;    ///< the base case as the loader merged it (defaults, grade)
  std::vector<StudyAxis> axes;
  std::string combine = "grid";  ///< "grid" or "zip"
  int runs = 0;                  ///< Monte Carlo runs of every point
  std::uint64_t seed = 0;        ///< the one seed of every point (common random numbers)
  nlohmann::json echo;           ///< the study file as read
};

/// One point of a study: the index of each axis's value, and its case document.
struct StudyPoint {
  int index = 0;
  std::vector<std::size_t> value_index;  ///< [axis]
  nlohmann::json case_doc;               ///< base_doc with the axis values set
  std::string origin;  ///< names the point in messages: "<study file> point <i> (key = value, ...)"
  std::string error;   ///< non-empty: the values could not be set (a failed point, saying why)
};

/// `count` values from `from` to `to`: linear from + (to - from) i / (count - 1), or log
/// from (to / from)^(i / (count - 1)); the ends are exact; count 1 is {from}.
std::vector<double> linear_values(double from, double to, int count);
std::vector<double> log_values(double from, double to, int count);

/// Merge `patch` onto `target`: objects key by key, every other value (null and arrays
/// included) replaces. (Unlike RFC 7386, null is a value, not a deletion: nullable case
/// keys such as /requirements/fine/by_time_s are set to null.)
void merge_overrides(nlohmann::json& target, const nlohmann::json& patch);

/// Parse a study document; `file` is the study file (base_case is resolved against its
/// folder). Throws InputError naming the file and the pointer.
Study parse_study(const JsonReader& r, const std::filesystem::path& file);
/// Read and parse a study file.
Study load_study(const std::filesystem::path& file);

/// Every point, in order: grid = the cartesian product with the last axis fastest; zip =
/// the i-th value of every axis.
std::vector<StudyPoint> study_points(const Study& s);

}  // namespace platalign
