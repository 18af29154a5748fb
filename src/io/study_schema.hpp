#pragma once
/// \file study_schema.hpp
/// The schema name of a sweep's study.json (docs/study-schema.md), shared by its writer
/// (src/sweep.cpp) and its reader (src/report/study_page.cpp), and the one way to open it.
#include <filesystem>
#include <string>

#include "io/json_reader.hpp"

namespace platalign {

inline constexpr const char* kStudyReportSchema = "platalign-study-report/1";

/// Read a study.json and check that it is an object whose /schema is kStudyReportSchema.
/// Throws InputError naming the file (and the key).
inline JsonReader load_study_report_json(const std::filesystem::path& file) {
  JsonReader d = load_json_file(file, "study report");
  if (!d.doc().is_object())
    d.fail("", std::string("expected a JSON object, got ") + d.doc().type_name());
  const std::string schema = d.text("/schema");
  if (schema != kStudyReportSchema)
    d.fail("/schema", "is \"" + schema + "\", expected \"" + kStudyReportSchema + "\"");
  return d;
}

}  // namespace platalign
