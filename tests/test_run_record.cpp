#define BOOST_TEST_MODULE run_record
// Unit tests of src/run_record.hpp: run.json and history.csv of one run.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <sstream>

#include "run_record.hpp"
#include "support/cases.hpp"
#include "units.hpp"

using namespace platalign;
namespace u = units;

namespace {
RunResult short_run() { return run_alignment(test::short_case(30.0), 1, 0); }
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string cell;
  while (std::getline(s, cell, ',')) out.push_back(cell);
  return out;
}
}  // namespace

// One column per state component of every block, from the layout, plus the fixed ones;
// every row has as many cells as the header, and the numbers are the run's, in units.
BOOST_AUTO_TEST_CASE(history_columns_follow_the_layout) {
  const std::vector<std::string> cols = history_columns();
  int others = 0;
  for (const StateBlock& b : kStateLayout) others += b.attitude ? 0 : b.size;
  BOOST_TEST(cols.size() == static_cast<std::size_t>(2 + 3 + kStates + 3 + 2 * others + 1));
  BOOST_TEST(cols[0] == "phase_id");
  BOOST_TEST(cols[5] == "phi_hat_x_arcsec");
  BOOST_TEST(cols.back() == "nees");
  const RunResult r = short_run();
  BOOST_REQUIRE(r.ok);
  std::istringstream csv(build_history_csv(r));
  std::string line;
  std::getline(csv, line);
  BOOST_TEST(split(line) == cols);
  int rows = 0;
  std::vector<std::string> last;
  const int coarse_rows = static_cast<int>(r.score.coarse_history_abg.size());
  while (std::getline(csv, line)) {
    last = split(line);
    BOOST_TEST(last.size() == cols.size());
    // Every cell a number (nan for the filter columns of a coarse row), phase_id coded.
    for (const std::string& cell : last) {
      std::size_t used = 0;
      const double v = std::stod(cell, &used);
      BOOST_TEST(used == cell.size(), "not a number: '" << cell << "' in " << line);
      BOOST_TEST((std::isnan(v) ? cell == "nan" : true), "NaN written as '" << cell << "'");
    }
    BOOST_TEST(last[0] == (rows < coarse_rows ? "0" : "1"), line);
    ++rows;
  }
  BOOST_TEST(rows == coarse_rows + static_cast<int>(r.score.fine.size()));
  const FineEpochScore& s = r.score.fine.back();
  BOOST_TEST(std::stod(last[3]) == s.abg(1) / u::arcsec, boost::test_tools::tolerance(1e-9));
  BOOST_TEST(std::stod(last.back()) == s.nees, boost::test_tools::tolerance(1e-9));
  // The drift-error column of x holds truth - estimate in deg/h.
  std::size_t col = 0;
  while (cols[col] != "drift_error_x_deg_per_h") ++col;
  BOOST_TEST(std::stod(last[col]) == s.error(kDrift) / u::deg_per_h,
             boost::test_tools::tolerance(1e-8));
}

BOOST_AUTO_TEST_CASE(run_json_carries_the_final_errors) {
  const Case c = test::short_case(30.0);
  const RunResult r = run_alignment(c, 1, 0);
  const nlohmann::json j = build_run_json(c, r);
  BOOST_TEST(j["schema"] == kRunSchema);
  BOOST_TEST(j["ok"].get<bool>());
  BOOST_TEST(j["fine"]["error"]["beta_arcsec"].get<double>() ==
             r.score.fine.back().abg(1) / u::arcsec);
  BOOST_TEST(j["fine"]["bias_error_ug"].size() == 3u);
  BOOST_TEST(j["coarse"]["error"]["alpha_arcsec"].get<double>() ==
             r.score.coarse_abg(0) / u::arcsec);
}
