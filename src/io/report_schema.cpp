#include "io/report_schema.hpp"

#include <string>

namespace platalign {

namespace {
JsonReader load_with_schema(const std::filesystem::path& file, const char* what,
                            const char* expected) {
  JsonReader d = load_json_file(file, what);
  if (!d.doc().is_object())
    d.fail("", std::string("expected a JSON object, got ") + d.doc().type_name());
  const std::string schema = d.text("/schema");
  if (schema != expected) d.fail("/schema", "is \"" + schema + "\", expected \"" + expected + "\"");
  return d;
}
}  // namespace

JsonReader load_report_json(const std::filesystem::path& file) {
  return load_with_schema(file, "report", kReportSchema);
}

JsonReader load_budget_json(const std::filesystem::path& file) {
  return load_with_schema(file, "budget", kBudgetSchema);
}

JsonReader load_observability_json(const std::filesystem::path& file) {
  return load_with_schema(file, "observability", kObservabilitySchema);
}

JsonReader load_design_json(const std::filesystem::path& file) {
  return load_with_schema(file, "design", kDesignSchema);
}

}  // namespace platalign
