#include "io/report_schema.hpp"

#include <string>

namespace platalign {

JsonReader load_report_json(const std::filesystem::path& file) {
  JsonReader d = load_json_file(file, "report");
  if (!d.doc().is_object())
    d.fail("", std::string("expected a JSON object, got ") + d.doc().type_name());
  const std::string schema = d.text("/schema");
  if (schema != kReportSchema)
    d.fail("/schema", "is \"" + schema + "\", expected \"" + kReportSchema + "\"");
  return d;
}

}  // namespace platalign
