// Unit tests of src/report/ (html_report.hpp, figures.hpp, layout.hpp, plots.hpp): a small Monte
// Carlo run in-process, its report.json rendered to index.html / report.md / plots/*.svg and
// checked against the document: well-formed markup, every section and plot present, every printed
// number equal to its report.json value to the printed precision, failures visible, bad input
// rejected with the file and key path and without touching the outputs.
#define BOOST_TEST_MODULE html_report
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <boost/test/unit_test.hpp>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "case.hpp"
#include "montecarlo.hpp"
#include "report.hpp"
#include "report/html_report.hpp"
#include "report/page.hpp"
#include "report/plots.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"
#include "support/xml_check.hpp"

using namespace platalign;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

using test::Node;
using test::XmlParser;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Is `printed` the value v to its printed precision (half a unit of its last digit)?
bool matches_printed(const std::string& printed, double v) {
  char* end = nullptr;
  const double t = std::strtod(printed.c_str(), &end);
  if (end == printed.c_str() || *end != '\0') return false;
  const auto e = printed.find_first_of("eE");
  const std::string mantissa = printed.substr(0, e);
  const int exponent = e == std::string::npos ? 0 : std::stoi(printed.substr(e + 1));
  const auto dot = mantissa.find('.');
  const int decimals = dot == std::string::npos ? 0 : static_cast<int>(mantissa.size() - dot - 1);
  const double half_unit = 0.5 * std::pow(10.0, exponent - decimals);
  return std::abs(t - v) <= half_unit * (1.0 + 1e-9) + 1e-300;
}

fs::path fresh_dir(const std::string& stem) { return test::fresh_dir("platalign_html_", stem); }

/// The short case of the tests: 10 s coarse + 50 s fine, defaults otherwise, with the
/// given claims (null: none), a reference to the paper by default (its Table 2 section).
Case short_case(const std::string& name, const json& claims,
                const std::string& reference = "paper") {
  json doc = {{"name", name},
              {"description", "10 s coarse + 50 s fine, defaults otherwise <&> \"quoted\""},
              {"reference", reference},
              {"site", {{"latitude_deg", 28.2}, {"longitude_deg", 112.9}, {"height_m", 50.0}}},
              {"timing", {{"coarse_duration_s", 10.0}, {"total_duration_s", 60.0}}},
              {"monte_carlo", {{"seed", 4242u}, {"runs", 20}}},
              {"claims", claims},
              {"assumptions",
               json::array({{{"parameter", "test"}, {"value", "a & b"}, {"reason", "x < y"}}})}};
  return parse_case(doc, name + ".json");
}

json passing_claims() {
  return json::array({{{"id", "coarse_level"},
                       {"phase", "coarse"},
                       {"quantity", "level"},
                       {"bound_arcsec", 1e4},
                       {"by_time_s", 10.0},
                       {"source", "test: a loose coarse bound"}},
                      {{"id", "fine_azimuth"},
                       {"phase", "fine"},
                       {"quantity", "azimuth"},
                       {"bound_arcsec", 1e4},
                       {"by_time_s", 60.0},
                       {"source", "test: a loose fine bound"}}});
}

json failing_claims() {
  json c = passing_claims();
  c.push_back({{"id", "tiny_fine_level"},
               {"phase", "fine"},
               {"quantity", "level"},
               {"bound_arcsec", 1e-6},
               {"by_time_s", 60.0},
               {"source", "test: a bound nobody meets"}});
  return c;
}

/// Run the Monte Carlo of a case and write DIR/report.json; returns the document.
json write_report_json(const Case& c, const fs::path& dir) {
  McOptions opt;
  opt.runs = c.monte_carlo.runs;
  opt.seed = c.monte_carlo.seed;
  opt.threads = 2;
  const McData d = run_monte_carlo(c, opt);
  ReportContext ctx;
  ctx.case_file = c.name + ".json";
  ctx.peak_rss_mb = peak_rss_mb();
  const json report = build_report(c, d, opt, ctx);
  write_file_atomic((dir / "report.json").string(), report.dump(1) + "\n");
  return report;
}

/// One passing and one failing case, generated once for all tests.
struct Reports {
  fs::path pass_dir, fail_dir;
  json pass_json, fail_json;
  ReportOutcome pass_outcome, fail_outcome;
  Reports() {
    pass_dir = fresh_dir("pass");
    fail_dir = fresh_dir("fail");
    pass_json = write_report_json(short_case("short_pass", passing_claims()), pass_dir);
    fail_json = write_report_json(short_case("short_fail", failing_claims()), fail_dir);
    pass_outcome = write_html_report(pass_dir);
    fail_outcome = write_html_report(fail_dir);
  }
  ~Reports() {
    std::error_code ec;
    fs::remove_all(pass_dir, ec);
    fs::remove_all(fail_dir, ec);
  }
};

const Reports& reports() {
  static const Reports r;
  return r;
}

const Node* find_by_attr(const Node& root, const std::string& attr, const std::string& value) {
  const Node* found = nullptr;
  root.visit([&](const Node& n) {
    if (!found && n.attr(attr) == value) found = &n;
  });
  return found;
}

/// Every data-key element's text against the report value at that pointer. Returns the
/// set of keys seen.
std::map<std::string, std::string> check_keyed_values(const Node& root,
                                                      const std::vector<const json*>& docs) {
  std::map<std::string, std::string> seen;
  root.visit([&](const Node& n) {
    const std::string key = n.attr("data-key");
    if (key.empty()) return;
    const std::string report_attr = n.attr("data-report");
    const std::size_t r = report_attr.empty() ? 0 : std::stoul(report_attr);
    BOOST_TEST_REQUIRE(r < docs.size());
    const json::json_pointer ptr(key);
    BOOST_TEST_REQUIRE(docs[r]->contains(ptr), "data-key " << key << " is not in report.json");
    const json& v = (*docs[r])[ptr];
    const std::string text = n.all_text();
    const double scale = n.attr("data-scale").empty() ? 1.0 : std::stod(n.attr("data-scale"));
    if (v.is_number()) {
      BOOST_TEST(matches_printed(text, scale * v.get<double>()),
                 key << ": printed '" << text << "', report.json " << v.dump() << " x " << scale);
    } else if (v.is_null()) {
      BOOST_TEST((text == "n/a" || text == "never"), key << ": null printed as '" << text << "'");
    } else if (v.is_string()) {
      BOOST_TEST(text == v.get<std::string>(), key << ": '" << text << "' vs " << v.dump());
    } else if (v.is_boolean()) {
      // A verdict-like flag reads yes/NO; a case input (the comparison's varied keys) as JSON.
      BOOST_TEST((text == (v.get<bool>() ? "yes" : "NO") || text == v.dump()),
                 key << ": '" << text << "'");
    } else if (v.is_array() || v.is_object()) {
      // A case input printed as JSON (the comparison's varied keys): it must parse back to
      // the very value.
      const json printed = json::parse(text, nullptr, false);
      BOOST_TEST((!printed.is_discarded() && printed == v),
                 key << ": '" << text << "' vs " << v.dump());
    } else {
      BOOST_ERROR(key << ": a " << v.type_name() << " printed as '" << text << "'");
    }
    seen[(report_attr.empty() ? "" : report_attr + ":") + key] = text;
  });
  return seen;
}

}  // namespace

BOOST_AUTO_TEST_CASE(printed_number_matcher) {
  BOOST_TEST(matches_printed("210.7", 210.65465636933513));
  BOOST_TEST(!matches_printed("210.6", 210.65465636933513));
  BOOST_TEST(matches_printed("1.541e-05", 1.540859671668532e-05));
  BOOST_TEST(matches_printed("20170601", 20170601.0));
}

BOOST_AUTO_TEST_CASE(every_file_and_plot_is_written) {
  const Reports& r = reports();
  for (const fs::path& dir : {r.pass_dir, r.fail_dir}) {
    for (const char* f : {"index.html", "report.md", "report.json"}) {
      BOOST_TEST_REQUIRE(fs::exists(dir / f), dir / f);
      BOOST_TEST(fs::file_size(dir / f) > 0u);
    }
    for (const std::string& name : report_plot_names()) {
      const fs::path svg = dir / "plots" / (name + ".svg");
      BOOST_TEST_REQUIRE(fs::exists(svg), svg);
      BOOST_TEST(fs::file_size(svg) > 0u);
      const std::string text = read(svg);
      BOOST_TEST(text.find("<svg") != std::string::npos, svg);
      BOOST_TEST(XmlParser(text).parse().tag == "svg");
    }
    // No scratch directory left behind.
    for (const auto& e : fs::directory_iterator(dir / "plots"))
      BOOST_TEST(e.path().extension() == ".svg", e.path());
  }
  BOOST_TEST(r.pass_outcome.files.size() == report_plot_names().size() + 2);
}

BOOST_AUTO_TEST_CASE(html_is_well_formed_self_contained_and_complete) {
  const Reports& r = reports();
  const std::string html = read(r.pass_dir / "index.html");
  Node root;
  BOOST_REQUIRE_NO_THROW(root = XmlParser(html).parse());
  BOOST_TEST(root.tag == "html");
  BOOST_TEST(html.find("<script") == std::string::npos);
  root.visit([](const Node& n) {
    BOOST_TEST(n.tag != "img");
    BOOST_TEST(n.tag != "link");
    for (const char* a : {"src", "href", "xlink:href"}) {
      const std::string v = n.attr(a);
      BOOST_TEST((v.empty() || v[0] == '#'), "external reference " << a << "=" << v);
    }
  });
  std::map<std::string, int> ids;
  root.visit([&](const Node& n) {
    if (!n.attr("id").empty()) ++ids[n.attr("id")];
  });
  for (const auto& [id, count] : ids)
    BOOST_TEST(count == 1, "id " << id << " used " << count << " times");

  for (const char* section :
       {"summary", "verdicts", "table2", "solvers", "predictions", "figs", "envelopes",
        "covariance", "histograms", "states", "nees", "run", "assumptions", "case"}) {
    const Node* s = find_by_attr(root, "id", section);
    BOOST_TEST_REQUIRE(s != nullptr, "section " << section);
    BOOST_TEST(s->tag == "section");
    bool has_content = false;
    s->visit([&](const Node& n) {
      has_content |= n.tag == "table" || n.tag == "svg" || n.tag == "pre";
    });
    BOOST_TEST(has_content, "section " << section << " is empty");
  }
  for (const std::string& name : report_plot_names()) {
    const Node* f = find_by_attr(root, "id", "fig-" + name);
    BOOST_TEST_REQUIRE(f != nullptr, "figure " << name);
    bool has_svg = false;
    f->visit([&](const Node& n) { has_svg |= n.tag == "svg"; });
    BOOST_TEST(has_svg, "figure " << name << " has no inline SVG");
  }
  // The case echo is the report's, verbatim.
  const Node* pre = nullptr;
  root.visit([&](const Node& n) {
    if (!pre && n.tag == "pre") pre = &n;
  });
  BOOST_TEST_REQUIRE(pre != nullptr);
  BOOST_TEST(json::parse(pre->all_text()) == r.pass_json["case"]["echo"]);
  // Text with markup characters arrives escaped and decodes back.
  BOOST_TEST(root.all_text().find("<&> \"quoted\"") != std::string::npos);
}

// The summary at the top: every verdict with its margin and time to bound, the runs,
// the filter's consistency and the headline figure; the case echo compact.
BOOST_AUTO_TEST_CASE(summary_reads_first_and_the_echo_is_compact) {
  for (const auto* dir : {&reports().pass_dir, &reports().fail_dir}) {
    const json doc = json::parse(read(*dir / "report.json"));
    const Node root = XmlParser(read(*dir / "index.html")).parse();
    const Node* summary = find_by_attr(root, "id", "summary");
    BOOST_TEST_REQUIRE(summary != nullptr);
    // It is the page's first section.
    const Node* first = nullptr;
    root.visit([&](const Node& n) {
      if (!first && n.tag == "section") first = &n;
    });
    BOOST_TEST(first == summary);
    const auto seen = check_keyed_values(*summary, {&doc});
    for (std::size_t i = 0; i < doc["verdicts"].size(); ++i) {
      const std::string v = "/verdicts/" + std::to_string(i);
      for (const char* k : {"/id", "/margin_arcsec", "/time_to_bound_s", "/three_sigma_arcsec",
                            "/bound_arcsec", "/by_time_s"})
        BOOST_TEST(seen.count(v + k) == 1u, v + k);
      const std::string id = doc["verdicts"][i]["id"].get<std::string>();
      const Node* c = find_by_attr(*summary, "data-claim", id);
      BOOST_TEST_REQUIRE(c != nullptr, id);
      BOOST_TEST(c->attr("class") ==
                 "verdict v-" + doc["verdicts"][i]["verdict"].get<std::string>());
    }
    for (const char* k : {"/runs/requested", "/phases/fine/nees/mean", "/phases/fine/nees/dof"})
      BOOST_TEST(seen.count(k) == 1u, k);
    const bool consistent = doc["phases"]["fine"]["nees"]["consistent"].get<bool>();
    BOOST_TEST(summary->all_text().find(consistent ? "consistent" : "inconsistent") !=
               std::string::npos);
    BOOST_TEST(find_by_attr(*summary, "id", "fig-headline") != nullptr);
    // The echo: one member per line only where a value does not fit in 100 columns.
    const Node* pre = nullptr;
    root.visit([&](const Node& n) {
      if (!pre && n.tag == "pre") pre = &n;
    });
    BOOST_TEST_REQUIRE(pre != nullptr);
    const std::string echo = pre->all_text();
    const std::string pretty = doc["case"]["echo"].dump(2);
    const auto lines = [](const std::string& t) { return std::count(t.begin(), t.end(), '\n'); };
    BOOST_TEST(lines(echo) * 2 < lines(pretty), lines(echo) << " vs " << lines(pretty));
    // Not one number per line: a vector of numbers is on one line.
    std::istringstream in(echo);
    for (std::string l; std::getline(in, l);) {
      const auto b = l.find_first_not_of(' ');
      BOOST_TEST(!(b != std::string::npos &&
                   (std::isdigit(static_cast<unsigned char>(l[b])) || l[b] == '-')),
                 "a line that is a lone number: '" << l << "'");
    }
    std::size_t widest = 0, start = 0;
    for (std::size_t k = echo.find('\n'); k != std::string::npos; k = echo.find('\n', start)) {
      widest = std::max(widest, k - start);
      start = k + 1;
    }
    BOOST_TEST(widest <= 100u + 40u);  // a long string value may run past the width
  }
}

BOOST_AUTO_TEST_CASE(printed_numbers_equal_the_report) {
  const Reports& r = reports();
  for (const auto* which : {&r.pass_dir, &r.fail_dir}) {
    const json& doc = which == &r.pass_dir ? r.pass_json : r.fail_json;
    const Node root = XmlParser(read(*which / "index.html")).parse();
    const auto seen = check_keyed_values(root, {&doc});
    BOOST_TEST(seen.size() > 150u);
    std::vector<std::string> required = {
        "/seed",
        "/runs/requested",
        "/runs/failed",
        "/performance/wall_s",
        "/performance/runs_per_s",
        "/performance/peak_rss_mb",
        "/performance/cvode/steps",
        "/phases/fine/nees/mean",
        "/phases/fine/nees/band95/0",
        "/predictions/coarse_level_three_sigma_bias_floor_arcsec",
        "/predictions/coarse_azimuth_three_sigma_drift_floor_arcsec",
        "/phases/fine/filter_sigma_beta_arcsec_rms"};
    for (const char* phase : {"coarse", "fine"})
      for (const char* a : {"alpha", "beta", "gamma"}) {
        required.push_back(std::string("/phases/") + phase + "/" + a + "_arcsec/three_sigma");
        required.push_back(std::string("/phases/") + phase + "/" + a +
                           "_arcsec/three_sigma_ci95/1");
        required.push_back(std::string("/phases/") + phase + "/" + a + "_arcsec/mean");
        required.push_back(std::string("/paper_table2/") + phase + "/" + a + "/three_sigma");
      }
    for (const char* s : {"paper", "triad", "optimal"})
      for (const char* a : {"alpha", "beta", "gamma"})
        required.push_back(std::string("/coarse_solver_comparison/") + s + "/" + a +
                           "_arcsec/three_sigma");
    for (std::size_t i = 0; i < doc["verdicts"].size(); ++i)
      for (const char* k :
           {"three_sigma_arcsec", "three_sigma_ci95_arcsec/0", "three_sigma_ci95_arcsec/1",
            "margin_arcsec", "bound_arcsec", "time_to_bound_s", "verdict"})
        required.push_back("/verdicts/" + std::to_string(i) + "/" + k);
    for (std::size_t i = 0; i < doc["assumptions"].size(); ++i)
      required.push_back("/assumptions/" + std::to_string(i) + "/reason");
    for (const auto& k : required) BOOST_TEST(seen.count(k) == 1u, "not printed: " << k);
  }
}

BOOST_AUTO_TEST_CASE(verdicts_are_marked_and_failures_shown) {
  const Reports& r = reports();
  BOOST_TEST(r.pass_outcome.failed == 0);
  BOOST_TEST(r.fail_outcome.failed == 1);
  BOOST_TEST(r.fail_outcome.claims == 3);
  for (const auto* which : {&r.pass_dir, &r.fail_dir}) {
    const json& doc = which == &r.pass_dir ? r.pass_json : r.fail_json;
    const Node root = XmlParser(read(*which / "index.html")).parse();
    for (const auto& v : doc["verdicts"]) {
      const Node* cell = find_by_attr(root, "data-claim", v["id"].get<std::string>());
      BOOST_TEST_REQUIRE(cell != nullptr, "no verdict cell for " << v["id"]);
      BOOST_TEST(
          cell->attr("class").find("v-" + v["verdict"].get<std::string>()) != std::string::npos,
          v["id"] << ": class '" << cell->attr("class") << "'");
    }
  }
  BOOST_TEST(r.fail_json["verdicts"][2]["verdict"] == "fail");
  const Node root = XmlParser(read(r.fail_dir / "index.html")).parse();
  const Node* tiny = find_by_attr(root, "data-claim", "tiny_fine_level");
  BOOST_TEST_REQUIRE(tiny != nullptr);
  BOOST_TEST(tiny->attr("class") == "verdict v-fail");
  BOOST_TEST(tiny->all_text().find("fail") != std::string::npos);
  // The Markdown twin shows it too, in the claim's row.
  const std::string md = read(r.fail_dir / "report.md");
  const auto row = md.find("| tiny\\_fine\\_level |");
  BOOST_TEST_REQUIRE(row != std::string::npos);
  const std::string line = md.substr(row, md.find('\n', row) - row);
  BOOST_TEST(line.find("fail") != std::string::npos, line);
}

BOOST_AUTO_TEST_CASE(markdown_twin_has_every_section_and_plot) {
  const Reports& r = reports();
  const std::string md = read(r.pass_dir / "report.md");
  for (const char* h : {"## Summary", "## Verdicts", "## Table 2", "## Coarse solver comparison",
                        "## Analytic predictions", "## Filter consistency (NEES",
                        "## Assumptions ledger", "## Case echo", "```json"})
    BOOST_TEST(md.find(h) != std::string::npos, h);
  for (const std::string& name : report_plot_names())
    BOOST_TEST(md.find("](plots/" + name + ".svg)") != std::string::npos, name);
  BOOST_TEST(md.find(format_number(
                 r.pass_json["phases"]["fine"]["beta_arcsec"]["three_sigma"].get<double>())) !=
             std::string::npos);
}

BOOST_AUTO_TEST_CASE(comparison_of_two_cases) {
  const Reports& r = reports();
  const fs::path out = fresh_dir("compare");
  const ReportOutcome o = write_comparison({r.pass_dir, r.fail_dir / "report.json"}, out);
  BOOST_TEST(o.failed == 1);
  for (const char* f : {"compare.html", "compare.md", "plots/compare_fine_envelopes.svg"}) {
    BOOST_TEST_REQUIRE(fs::exists(out / f), f);
    BOOST_TEST(fs::file_size(out / f) > 0u);
  }
  const Node root = XmlParser(read(out / "compare.html")).parse();
  const auto seen = check_keyed_values(root, {&r.pass_json, &r.fail_json});
  for (const char* rep : {"0:", "1:"})
    for (const char* phase : {"coarse", "fine"})
      for (const char* a : {"alpha", "beta", "gamma"})
        BOOST_TEST(seen.count(std::string(rep) + "/phases/" + phase + "/" + a +
                              "_arcsec/three_sigma") == 1u);
  // What differs between the cases: a key is listed exactly when its values differ.
  const Node* varied = find_by_attr(root, "id", "varied");
  BOOST_TEST_REQUIRE(varied != nullptr);
  std::set<std::string> listed;
  varied->visit([&](const Node& n) {
    const std::string k = n.attr("data-key");
    if (!k.starts_with("/case/echo")) return;
    listed.insert(k);
  });
  BOOST_TEST(!listed.empty());
  for (const std::string& k : listed) {
    const json::json_pointer p(k);
    const bool in0 = r.pass_json.contains(p), in1 = r.fail_json.contains(p);
    BOOST_TEST((in0 != in1 || r.pass_json[p] != r.fail_json[p]), k << " is listed but equal");
  }
  // ...and every differing scalar of the echo is listed (or sits inside a listed value).
  const json flat0 = r.pass_json["case"]["echo"].flatten();
  const json flat1 = r.fail_json["case"]["echo"].flatten();
  for (auto it = flat0.begin(); it != flat0.end(); ++it) {
    if (it.key() == "/name" || it.key() == "/description" || it.key().starts_with("/assumptions"))
      continue;
    if (flat1.contains(it.key()) && flat1[it.key()] == it.value()) continue;
    bool covered = false;
    for (const std::string& k : listed) covered |= ("/case/echo" + it.key()).starts_with(k);
    BOOST_TEST(covered, it.key() << " differs but is not listed");
  }
  // Time to bound per claim, per case, from the report.
  for (std::size_t i = 0; i < r.fail_json["verdicts"].size(); ++i)
    BOOST_TEST(seen.count("1:/verdicts/" + std::to_string(i) + "/time_to_bound_s") == 1u);
  const Node* tiny = find_by_attr(root, "data-claim", "tiny_fine_level");
  BOOST_TEST_REQUIRE(tiny != nullptr);
  BOOST_TEST(tiny->attr("class") == "verdict v-fail");
  const std::string md = read(out / "compare.md");
  BOOST_TEST(md.find("short\\_pass") != std::string::npos);  // Markdown-escaped
  BOOST_TEST(md.find("](plots/compare_fine_envelopes.svg)") != std::string::npos);
  fs::remove_all(out);
}

// ---------------------------------------------------------------------------------------
// Bad input: exit-2 errors naming the file and key path; outputs untouched.

namespace {

/// A copy of the passing report with `edit` applied, in its own directory.
fs::path edited_report(const std::string& stem, const std::function<void(json&)>& edit) {
  const fs::path dir = fresh_dir(stem);
  json doc = reports().pass_json;
  edit(doc);
  std::ofstream(dir / "report.json") << doc.dump();
  return dir;
}

void expect_input_error(const fs::path& dir, const std::vector<std::string>& fragments) {
  try {
    (void)write_html_report(dir);
    BOOST_ERROR("accepted bad input in " << dir);
  } catch (const ReportInputError& e) {
    const std::string msg = e.what();
    BOOST_TEST_MESSAGE("rejected: " << msg);
    BOOST_TEST(msg.find((dir / "report.json").string()) != std::string::npos, msg);
    for (const auto& f : fragments)
      BOOST_TEST(msg.find(f) != std::string::npos, "'" << f << "' not in: " << msg);
  }
  BOOST_TEST(!fs::exists(dir / "index.html"));
  BOOST_TEST(!fs::exists(dir / "report.md"));
  BOOST_TEST(!fs::exists(dir / "plots"));
}

}  // namespace

BOOST_AUTO_TEST_CASE(missing_malformed_and_wrong_reports_are_rejected) {
  const fs::path empty = fresh_dir("missing");
  expect_input_error(empty, {"cannot open"});

  const fs::path malformed = fresh_dir("malformed");
  std::ofstream(malformed / "report.json") << "{\"schema\": \"platalign-report/1\", ";
  expect_input_error(malformed, {"malformed JSON"});

  expect_input_error(edited_report("schema", [](json& d) { d["schema"] = "platalign-report/0"; }),
                     {"/schema", "platalign-report/1"});
  expect_input_error(
      edited_report("nokey",
                    [](json& d) { d["phases"]["fine"]["beta_arcsec"].erase("three_sigma"); }),
      {"/phases/fine/beta_arcsec/three_sigma", "missing"});
  expect_input_error(edited_report("notop", [](json& d) { d.erase("envelopes"); }),
                     {"/envelopes", "missing"});
  expect_input_error(
      edited_report("type", [](json& d) { d["verdicts"][1]["bound_arcsec"] = "ten"; }),
      {"/verdicts/1/bound_arcsec", "expected a number"});
  expect_input_error(
      edited_report("length", [](json& d) { d["envelopes"]["fine"]["t_s"].erase(0); }),
      {"/envelopes/fine/t_s"});
  expect_input_error(
      edited_report("verdict", [](json& d) { d["verdicts"][0]["verdict"] = "maybe"; }),
      {"/verdicts/0/verdict", "maybe"});
  for (const char* s :
       {"missing", "malformed", "schema", "nokey", "notop", "type", "length", "verdict"})
    fs::remove_all(fs::temp_directory_path() /
                   ("platalign_html_" + std::string(s) + "_" + std::to_string(::getpid())));
}

BOOST_AUTO_TEST_CASE(missing_gnuplot_is_a_clear_error_and_leaves_the_old_page) {
  const fs::path dir = edited_report("nognuplot", [](json&) {});
  const std::string sentinel = "<html><body>previous page</body></html>\n";
  std::ofstream(dir / "index.html") << sentinel;
  const char* old = std::getenv("PLATALIGN_GNUPLOT");
  const std::optional<std::string> saved = old ? std::optional<std::string>(old) : std::nullopt;
  ::setenv("PLATALIGN_GNUPLOT", "/nonexistent/gnuplot", 1);
  try {
    (void)write_html_report(dir);
    BOOST_ERROR("rendered without gnuplot");
  } catch (const plots::PlotError& e) {
    BOOST_TEST_MESSAGE("rejected: " << e.what());
    BOOST_TEST(std::string(e.what()).find("gnuplot not found") != std::string::npos, e.what());
  }
  if (saved)
    ::setenv("PLATALIGN_GNUPLOT", saved->c_str(), 1);
  else
    ::unsetenv("PLATALIGN_GNUPLOT");
  BOOST_TEST(read(dir / "index.html") == sentinel);
  BOOST_TEST(!fs::exists(dir / "report.md"));
  // --no-plots needs no gnuplot and still gives a complete, well-formed page.
  ::setenv("PLATALIGN_GNUPLOT", "/nonexistent/gnuplot", 1);
  ReportOptions opt;
  opt.plots = false;
  BOOST_CHECK_NO_THROW(write_html_report(dir, opt));
  if (saved)
    ::setenv("PLATALIGN_GNUPLOT", saved->c_str(), 1);
  else
    ::unsetenv("PLATALIGN_GNUPLOT");
  BOOST_TEST(XmlParser(read(dir / "index.html")).parse().tag == "html");
  fs::remove_all(dir);
}

namespace {

/// The vertices of every line drawn in `stroke` (gnuplot's spelling, "rgb(200,   0,   0)"),
/// one list per line (a move in a path starts a new one).
std::vector<std::vector<std::pair<double, double>>> svg_paths(const std::string& svg,
                                                              const std::string& stroke) {
  std::vector<std::vector<std::pair<double, double>>> paths;
  for (std::size_t at = svg.find(" d='", svg.find("</defs>")); at != std::string::npos;
       at = svg.find(" d='", at + 1)) {
    const std::size_t tag = svg.rfind('<', at);
    if (svg.substr(tag, at - tag).find(stroke) == std::string::npos) continue;
    const std::size_t end = svg.find('\'', at + 4);
    std::istringstream in(svg.substr(at + 4, end - at - 4));
    std::string tok;
    while (in >> tok) {
      if (tok[0] == 'M') paths.emplace_back();  // a move starts a new line
      if (tok[0] == 'M' || tok[0] == 'L') tok.erase(0, 1);
      const auto comma = tok.find(',');
      if (comma == std::string::npos || paths.empty()) continue;
      paths.back().emplace_back(std::stod(tok.substr(0, comma)), std::stod(tok.substr(comma + 1)));
    }
  }
  return paths;
}

}  // namespace

// A line is thinned to what its canvas shows: 2000 collinear points become a handful, a
// one-point spike stays, a gap stays a gap; the SVG is compacted and still well formed.
BOOST_AUTO_TEST_CASE(plots_are_thinned_and_compacted_without_losing_a_peak) {
  const fs::path dir = fresh_dir("thin");
  plots::Plot p;
  p.name = "thin";
  p.hlines.push_back({.y = 500.0,
                      .title = "",
                      .color = "#7f7f7f",
                      .style = plots::Style::kDotted,
                      .label = "a labelled line d='9.87654' points = '3.14159'",
                      .label_side = plots::LabelSide::kBelowRight});
  plots::Series line;
  line.color = "#c80000";
  for (int i = 0; i < 2000; ++i) {
    line.x.push_back(i);
    line.y.push_back(i == 700 ? 5000.0 : i);  // a straight line and one spike
  }
  line.y[1500] = NAN;  // a gap
  p.series.push_back(line);
  plots::render({p}, dir);
  const std::string svg = read(dir / "thin.svg");
  BOOST_REQUIRE_NO_THROW(XmlParser(svg).parse());
  // A label's text is its own, whatever it holds (the coordinates are rounded only in
  // the tags' d= and points= attributes).
  BOOST_TEST(svg.find("a labelled line d='9.87654' points = '3.14159'") != std::string::npos);
  // The data: the line either side of the gap.
  auto paths = svg_paths(svg, "rgb(200,   0,   0)");
  std::sort(paths.begin(), paths.end(),
            [](const auto& a, const auto& b) { return a.front().first < b.front().first; });
  BOOST_TEST_REQUIRE(paths.size() == 2u);
  const auto& before = paths[0];
  const auto& after = paths[1];
  BOOST_TEST(before.size() <= 8u, before.size() << " vertices before the gap");
  BOOST_TEST(after.size() <= 4u, after.size() << " vertices after the gap");
  BOOST_TEST(after.front().first > before.back().first);
  // The spike: one vertex far above its neighbours (SVG y grows downwards).
  double top = 1e9, next = 1e9;
  for (const auto& [x, y] : before) {
    if (y < top) {
      next = top;
      top = y;
    } else {
      next = std::min(next, y);
    }
  }
  BOOST_TEST(next - top > 100.0, "spike at " << top << ", next highest " << next);
  // Compacted: coordinates to 0.1 px, no empty group, no spelled-out default.
  for (const auto& v : paths)
    for (const auto& [x, y] : v) {
      BOOST_TEST(std::abs(x * 10 - std::round(x * 10)) < 1e-9);
      BOOST_TEST(std::abs(y * 10 - std::round(y * 10)) < 1e-9);
    }
  BOOST_TEST(svg.find("stroke-linecap=\"butt\"") == std::string::npos);
  for (std::size_t g = svg.find("<g "); g != std::string::npos; g = svg.find("<g ", g + 1)) {
    std::size_t k = svg.find('>', g) + 1;
    while (std::isspace(static_cast<unsigned char>(svg[k]))) ++k;
    BOOST_TEST(svg.compare(k, 4, "</g>") != 0, "empty group at " << g);
  }
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(gnuplot_failure_carries_its_message) {
  const fs::path dir = fresh_dir("badplot");
  plots::Plot p;
  p.name = "ok";
  plots::Series s;
  s.x = {0.0, 1.0};
  s.y = {1.0, 2.0};
  p.series.push_back(s);
  plots::Plot bad = p;
  bad.name = "bad";
  bad.key_position = "nowhere_valid_zzz";  // gnuplot rejects the `set key` command
  BOOST_CHECK_THROW(plots::render({p, bad}, dir), plots::PlotError);
  BOOST_TEST(!fs::exists(dir / "ok.svg"));                                   // all or nothing
  BOOST_CHECK_THROW(plots::render({plots::Plot{}}, dir), plots::PlotError);  // empty name
  plots::render({p}, dir);
  BOOST_TEST(fs::file_size(dir / "ok.svg") > 0u);
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------------
// The executable's exit codes for report/compare (skipped if it is not built yet).

using test::cli_status;

// A comparison published into a folder that already holds a case report: only its own
// files are replaced (the case's pages and plots stay); --no-plots removes its old plot;
// entries merely named like scratch are not its own: kept.
BOOST_AUTO_TEST_CASE(comparison_is_published_as_a_unit_beside_other_files) {
  const Reports& r = reports();
  const fs::path out = edited_report("compare_unit", [](json&) {});
  ReportOptions no_plots;
  no_plots.plots = false;
  (void)write_html_report(out, no_plots);
  const std::string case_page = read(out / "index.html");
  fs::create_directories(out / "plots" / ".gnuplot-tmp-4242-0");
  for (const char* f : {"plots/compare_fine_envelopes.svg", "plots/fig3_coarse_alpha.svg",
                        "compare.html.tmp.4242", "compare.md"})
    std::ofstream(out / f) << "OLD";
  const ReportOutcome o = write_comparison({r.pass_dir, r.fail_dir}, out, no_plots);
  BOOST_TEST(o.failed == 1);
  for (const auto& f : o.files) BOOST_TEST(fs::exists(f), f);  // named as published
  BOOST_TEST(read(out / "compare.md") != "OLD");
  BOOST_TEST(!fs::exists(out / "plots" / "compare_fine_envelopes.svg"));  // not redrawn
  BOOST_TEST(read(out / "plots" / "fig3_coarse_alpha.svg") == "OLD");     // not its own
  BOOST_TEST(read(out / "index.html") == case_page);
  BOOST_TEST(fs::exists(out / "report.json"));
  BOOST_TEST(read(out / "compare.html.tmp.4242") == "OLD");
  BOOST_TEST(fs::is_directory(out / "plots" / ".gnuplot-tmp-4242-0"));
  for (const auto& e : fs::directory_iterator(out))  // no staging folder left
    BOOST_TEST(e.path().filename().string().rfind(".platalign-", 0) != 0, e.path());
  fs::remove_all(out);
}

BOOST_AUTO_TEST_CASE(cli_exit_codes) {
  if (!fs::exists(fs::path(PLATALIGN_BINARY_DIR) / "src" / "platalign")) {
    BOOST_TEST_MESSAGE("platalign executable not built; skipped");
    return;
  }
  // Copies: the commands below rewrite the pages.
  const fs::path pass = edited_report("cli_pass", [](json&) {});
  const fs::path fail = fresh_dir("cli_fail");
  fs::copy_file(reports().fail_dir / "report.json", fail / "report.json");
  const fs::path missing = fresh_dir("cli_missing");
  BOOST_TEST(cli_status("report " + missing.string()) == 2);
  BOOST_TEST(cli_status("report " + pass.string() + " --no-plots") == 0);
  BOOST_TEST(cli_status("report " + fail.string() + " --strict --no-plots") == 1);
  BOOST_TEST(cli_status("report " + fail.string() + " --no-plots") == 0);
  const fs::path out = fresh_dir("cli_compare");
  BOOST_TEST(cli_status("compare " + pass.string() + " " + missing.string() + " --out " +
                        out.string()) == 2);
  BOOST_TEST(!fs::exists(out / "compare.html"));
  BOOST_TEST(cli_status("compare " + pass.string() + " " + fail.string() + " --out " +
                        out.string() + " --no-plots") == 0);
  BOOST_TEST(cli_status("report --no-such-option " + pass.string()) == 2);
  BOOST_TEST(cli_status("--help") == 0);
  BOOST_TEST(cli_status("report --help") == 0);
  BOOST_TEST(cli_status("--version") == 0);
  for (const auto& d : {pass, fail, missing, out}) fs::remove_all(d);
}

// ---------------------------------------------------------------------------------------
// The pages iterate the document's own layout: /state_layout and /coarse_solvers.

BOOST_AUTO_TEST_CASE(state_blocks_and_solvers_come_from_the_document) {
  const fs::path dir = edited_report("layout", [](json& d) {
    // A fourth state block, "tsf", whose numbers are copies of the drift block's.
    d["state_layout"] = json::parse(R"([
      {"id":"phi","title":"attitude error","symbol":"\u03c6","size":3,"unit":"arcsec","unit_label":"\u2033",
       "components":["x","y","z"],"attitude":true},
      {"id":"drift","title":"gyro drift","symbol":"D_F","size":3,"unit":"deg_per_h","unit_label":"deg/h",
       "components":["x","y","z"],"attitude":false},
      {"id":"bias","title":"accelerometer bias","symbol":"K_a0","size":3,"unit":"ug","unit_label":"\u00b5g",
       "components":["x","y","z"],"attitude":false},
      {"id":"tsf","title":"torquer scale factor","symbol":"K_T","size":2,"unit":"ppm","unit_label":"ppm",
       "components":["x","y"],"attitude":false}])");
    for (const char* c : {"x", "y"}) {
      const std::string from = std::string("drift_error_") + c + "_deg_per_h";
      const std::string to = std::string("tsf_error_") + c + "_ppm";
      d["phases"]["fine"][to] = d["phases"]["fine"][from];
      d["envelopes"]["fine"][to] = d["envelopes"]["fine"][from];
      for (const char* stat : {"mean", "rms"})
        d["phases"]["fine"][std::string("filter_sigma_tsf_") + c + "_ppm_" + stat] =
            d["phases"]["fine"][std::string("filter_sigma_drift_") + c + "_deg_per_h_" + stat];
    }
    d["coarse_solvers"] = json::parse(
        R"([{"id":"optimal","title":"optimal fit"},{"id":"paper","title":"the paper method"}])");
  });
  const JsonReader doc = load_case_report(dir / "report.json");
  const std::vector<std::string> names = report_plot_names(doc);
  BOOST_TEST(names.size() == report_plot_names().size() + 1);
  BOOST_TEST(std::count(names.begin(), names.end(), "envelope_fine_tsf") == 1);
  ReportOptions opt;
  opt.plots = false;
  (void)write_html_report(dir, opt);
  const std::string html = read(dir / "index.html");
  const Node root = XmlParser(html).parse();
  const auto seen = check_keyed_values(root, {&doc.doc()});
  BOOST_TEST(seen.count("/phases/fine/tsf_error_y_ppm/three_sigma") == 1u);
  BOOST_TEST(seen.count("/phases/fine/filter_sigma_tsf_x_ppm_rms") == 1u);
  BOOST_TEST(seen.count("/phases/fine/tsf_error_z_ppm/three_sigma") == 0u);
  BOOST_TEST(find_by_attr(root, "id", "fig-envelope_fine_tsf") != nullptr);
  BOOST_TEST(
      html.find(
          "Gyro drift D_F, accelerometer bias K_a0 and torquer scale factor K_T estimation") !=
      std::string::npos);
  BOOST_TEST(html.find("the paper method: 3\u03C3") != std::string::npos);
  BOOST_TEST(html.find("TRIAD: 3\u03C3") == std::string::npos);
  BOOST_TEST(html.find("optimal fit (the case&#39;s)") != std::string::npos);
  BOOST_TEST(seen.count("/coarse_solver_comparison/triad/beta_arcsec/three_sigma") == 0u);
  BOOST_TEST(seen.count("/coarse_solver_comparison/paper/beta_arcsec/three_sigma") == 1u);
  fs::remove_all(dir);

  // A malformed layout entry is bad input naming its key.
  expect_input_error(
      edited_report("badlayout",
                    [](json& d) {
                      d["state_layout"] = json::array({{{"id", "drift"}, {"title", "gyro drift"}}});
                    }),
      {"/state_layout/0/symbol", "missing"});
  fs::remove_all(fs::temp_directory_path() /
                 ("platalign_html_badlayout_" + std::to_string(::getpid())));
}

BOOST_AUTO_TEST_CASE(default_plot_names_are_todays) {
  const std::vector<std::string> names = report_plot_names();
  BOOST_TEST(names.size() == 24u);
  BOOST_TEST(names.front() == "headline");  // the summary's figure
  BOOST_TEST(names[1] == "fig3_coarse_alpha");
  BOOST_TEST(names[18] == "hist_fine_gamma");
  BOOST_TEST(names[19] == "envelope_fine_drift");
  BOOST_TEST(names[20] == "envelope_fine_bias");
  BOOST_TEST(names[21] == "lincov_coarse");
  BOOST_TEST(names[22] == "lincov_fine");
  BOOST_TEST(names.back() == "nees_fine");
}

// ---------------------------------------------------------------------------------------
// Failed runs: counted in the headline, and a report whose run 0 failed still renders.

// What the tool wrote when run 0 failed: a sample run without its series. It used to stop
// the page with "/sample_run/coarse: missing" (exit 2 of `run` and `report`).
BOOST_AUTO_TEST_CASE(a_report_whose_sample_run_failed_renders) {
  const fs::path dir = edited_report("run0failed", [](json& d) {
    d["sample_run"] = {{"run", 0}, {"ok", false}, {"failure", "fine filter diverged: test"}};
  });
  ReportOutcome o;
  BOOST_REQUIRE_NO_THROW(o = write_html_report(dir));
  for (const std::string& name : report_plot_names())
    BOOST_TEST(fs::exists(dir / "plots" / (name + ".svg")), name);
  const std::string html = read(dir / "index.html");
  const Node root = XmlParser(html).parse();
  BOOST_TEST(find_by_attr(root, "id", "fig-fig3_coarse_alpha") != nullptr);
  BOOST_TEST(html.find("No sample run to draw") != std::string::npos);
  BOOST_TEST(html.find("fine filter diverged: test") != std::string::npos);
  BOOST_TEST(read(dir / "report.md").find("No sample run to draw") != std::string::npos);
  fs::remove_all(dir);
}

namespace {

/// The short case with the filter's feedback sign flipped: every run diverges.
Case diverging_case() {
  Case c = short_case("short_diverged", passing_claims());
  c.fine.feedback_sign = -1;
  return c;
}

}  // namespace

BOOST_AUTO_TEST_CASE(failed_runs_are_in_the_headline_with_each_reason) {
  const fs::path dir = fresh_dir("diverged");
  const json doc = write_report_json(diverging_case(), dir);
  BOOST_REQUIRE(doc["runs"]["failed"].get<int>() > 0);
  ReportOutcome o;
  BOOST_REQUIRE_NO_THROW(o = write_html_report(dir));
  BOOST_TEST(o.failed == 2);  // both loose claims: more failed runs than the allowance (0)
  const std::string html = read(dir / "index.html");
  const Node root = XmlParser(html).parse();
  const auto seen = check_keyed_values(root, {&doc});
  for (const char* k : {"/runs/failed", "/runs/failed_fraction", "/runs/failed_run_allowance",
                        "/verdicts/0/reason", "/verdicts/1/reason"})
    BOOST_TEST(seen.count(k) == 1u, "not printed once: " << k);
  // The count is in the summary at the top, marked as a failure.
  const Node* summary = find_by_attr(root, "id", "summary");
  BOOST_REQUIRE(summary != nullptr);
  const Node* count = find_by_attr(*summary, "data-key", "/runs/failed");
  BOOST_REQUIRE(count != nullptr);
  BOOST_TEST(count->attr("class").find("v-fail") != std::string::npos);
  BOOST_TEST(summary->all_text().find("runs failed") != std::string::npos);
  const std::string md = read(dir / "report.md");
  const std::string n = std::to_string(doc["runs"]["failed"].get<int>());
  BOOST_TEST(md.find(n + " of " + std::to_string(doc["runs"]["requested"].get<int>()) +
                     " runs failed") != std::string::npos);
  BOOST_TEST(md.find(report::md_escape(doc["verdicts"][0]["reason"].get<std::string>())) !=
             std::string::npos);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(no_failed_run_says_so) {
  const Node root = XmlParser(read(reports().pass_dir / "index.html")).parse();
  const Node* summary = find_by_attr(root, "id", "summary");
  BOOST_REQUIRE(summary != nullptr);
  BOOST_TEST(summary->all_text().find(" runs succeeded.") != std::string::npos);
  BOOST_TEST(find_by_attr(*summary, "data-key", "/runs/requested") != nullptr);
  BOOST_TEST(read(reports().pass_dir / "report.md").find("All 20 runs succeeded.") !=
             std::string::npos);
  BOOST_TEST(reports().pass_json["sample_run"]["run"] == 0);
}

// ---------------------------------------------------------------------------------------
// Requirements are the user's: the paper's numbers only for "reference": "paper"; a case
// without requirements says so; a verdict on an inconsistent filter shows why.

namespace {

/// The short case without the paper and without requirements, and one whose filter is
/// mistuned (P0 attitude 0.1"/1" after a coarse alignment good to tens of arcsec, 80 deg N:
/// NEES in the thousands) with the loose claims, generated once.
struct OwnReports {
  fs::path none_dir, mistuned_dir;
  json none_json, mistuned_json;
  ReportOutcome none_outcome, mistuned_outcome;
  OwnReports() {
    none_dir = fresh_dir("none");
    mistuned_dir = fresh_dir("mistuned");
    none_json = write_report_json(short_case("short_none", nullptr, "none"), none_dir);
    Case m = short_case("short_mistuned", passing_claims(), "none");
    json doc = m.echo;
    doc["site"]["latitude_deg"] = 80.0;
    doc["fine"]["P0"]["level_sigma_arcsec"] = 0.1;
    doc["fine"]["P0"]["azimuth_sigma_arcsec"] = 1.0;
    m = parse_case(doc, "short_mistuned.json");
    mistuned_json = write_report_json(m, mistuned_dir);
    ReportOptions opt;
    opt.plots = false;
    none_outcome = write_html_report(none_dir, opt);
    mistuned_outcome = write_html_report(mistuned_dir, opt);
  }
  ~OwnReports() {
    std::error_code ec;
    fs::remove_all(none_dir, ec);
    fs::remove_all(mistuned_dir, ec);
  }
};

const OwnReports& own_reports() {
  static const OwnReports r;
  return r;
}

}  // namespace

BOOST_AUTO_TEST_CASE(table2_only_for_a_paper_reference) {
  // The paper case: its Table 2 section, the paper's column in the solver table.
  const std::string paper_html = read(reports().pass_dir / "index.html");
  const Node paper = XmlParser(paper_html).parse();
  BOOST_TEST(find_by_attr(paper, "id", "table2") != nullptr);
  BOOST_TEST(find_by_attr(paper, "id", "results") == nullptr);
  BOOST_TEST(paper_html.find("paper Table 2 3\u03C3") != std::string::npos);
  // Another case: no paper number anywhere, its own results table instead.
  const OwnReports& r = own_reports();
  BOOST_TEST(!r.none_json.contains("paper_table2"));
  const std::string html = read(r.none_dir / "index.html");
  const Node root = XmlParser(html).parse();
  BOOST_TEST(find_by_attr(root, "id", "table2") == nullptr);
  const Node* results = find_by_attr(root, "id", "results");
  BOOST_REQUIRE(results != nullptr);
  const auto seen = check_keyed_values(root, {&r.none_json});
  for (const auto& [key, text] : seen) BOOST_TEST(key.find("paper_table2") == std::string::npos);
  for (const char* phase : {"coarse", "fine"})
    for (const char* a : {"alpha", "beta", "gamma"}) {
      const std::string p = std::string("/phases/") + phase + "/" + a + "_arcsec";
      BOOST_TEST(find_by_attr(*results, "data-key", p + "/mean") != nullptr, p);
      BOOST_TEST(find_by_attr(*results, "data-key", p + "/three_sigma") != nullptr, p);
      BOOST_TEST(find_by_attr(*results, "data-key", p + "/three_sigma_ci95/0") != nullptr, p);
    }
  BOOST_TEST(html.find("paper Table 2") == std::string::npos);
  BOOST_TEST(html.find("Table 2: paper vs ours") == std::string::npos);
  const std::string md = read(r.none_dir / "report.md");
  BOOST_TEST(md.find("## Results") != std::string::npos);
  BOOST_TEST(md.find("## Table 2") == std::string::npos);
}

BOOST_AUTO_TEST_CASE(a_case_without_requirements_says_so) {
  const OwnReports& r = own_reports();
  BOOST_TEST(r.none_json["verdicts"].empty());
  BOOST_TEST(r.none_outcome.claims == 0);
  const Node root = XmlParser(read(r.none_dir / "index.html")).parse();
  const Node* verdicts = find_by_attr(root, "id", "verdicts");
  BOOST_REQUIRE(verdicts != nullptr);
  BOOST_TEST(verdicts->all_text().find("No requirements given") != std::string::npos);
  BOOST_TEST(read(r.none_dir / "report.md").find("No requirements given") != std::string::npos);
  // Side by side with a case that has claims: its row says so too.
  const fs::path out = fresh_dir("compare_none");
  ReportOptions opt;
  opt.plots = false;
  (void)write_comparison({r.none_dir, reports().pass_dir}, out, opt);
  const std::string cmp = read(out / "compare.md");
  BOOST_TEST(cmp.find("no requirements given") != std::string::npos);
  BOOST_TEST(cmp.find("| none |") != std::string::npos);  // the reference column
  BOOST_TEST(cmp.find("| paper |") != std::string::npos);
  fs::remove_all(out);
}

BOOST_AUTO_TEST_CASE(a_verdict_on_an_inconsistent_filter_shows_why) {
  const OwnReports& r = own_reports();
  const json& fine = r.mistuned_json["verdicts"][1];
  BOOST_REQUIRE(fine["phase"] == "fine");
  BOOST_TEST_MESSAGE("mistuned NEES " << fine["consistency"]);
  BOOST_TEST(fine["consistency"]["consistent"] == false);
  BOOST_TEST(fine["verdict"] == "indeterminate");
  BOOST_TEST(fine["statistical_verdict"] == "pass");
  BOOST_TEST(r.mistuned_outcome.indeterminate == 1);
  const std::string html = read(r.mistuned_dir / "index.html");
  const Node root = XmlParser(html).parse();
  const auto seen = check_keyed_values(root, {&r.mistuned_json});
  for (const char* k :
       {"/verdicts/1/reason", "/verdicts/1/consistency/nees_mean",
        "/verdicts/1/consistency/nees_band95/0", "/verdicts/1/consistency/nees_band95/1"})
    BOOST_TEST(seen.count(k) == 1u, "not printed: " << k);
  const Node* cell = find_by_attr(root, "data-claim", "fine_azimuth");
  BOOST_REQUIRE(cell != nullptr);
  BOOST_TEST(cell->attr("class") == "verdict v-indeterminate");
  BOOST_TEST(html.find("filter inconsistent: NEES ") != std::string::npos);
  BOOST_TEST(read(r.mistuned_dir / "report.md").find("filter inconsistent: NEES ") !=
             std::string::npos);
}

// An inlined figure's ids get the plot's prefix (and a suffix where gnuplot repeats one),
// its references the prefix, and nothing else changes: the expected page text is written
// out by hand, including the openers the scan must not take (an id= without the space
// before it, an unterminated id, a '#' that is not a reference).
BOOST_AUTO_TEST_CASE(inlined_svg_ids_and_references_are_prefixed) {
  test::TempDir dir;
  const std::string svg =
      "<?xml version=\"1.0\"?>\n<svg width='10'>\n<title>Gnuplot</title>\n"
      "<defs><path id='dot' d='M0 0h1'/></defs>\n"
      "<g id=\"gnuplot_plot_1\"><use href='#dot' fill='url(#dot)'/></g>\n"
      "<g\tid='gnuplot_plot_1' hid='x'><use href=\"#dot\"/></g>\n"
      "<g id='gnuplot_plot_1'><text>hue #dot uid=1</text></g>\n"
      "<g id='open\n</svg>\n";
  {
    std::ofstream out(dir.path / "f1.svg");
    out << svg;
  }
  report::Page page;
  page.title = "t";
  page.figures({{"f1", "cap <1>"}});
  const std::string html = report::render_html(page, dir.path, true);
  const std::string expected =
      "<svg width='10'>\n<title>cap &lt;1&gt;</title>\n"
      "<defs><path id='f1-dot' d='M0 0h1'/></defs>\n"
      "<g id=\"f1-gnuplot_plot_1\"><use href='#f1-dot' fill='url(#f1-dot)'/></g>\n"
      "<g\tid='f1-gnuplot_plot_1-2' hid='x'><use href=\"#f1-dot\"/></g>\n"
      "<g id='f1-gnuplot_plot_1-3'><text>hue #dot uid=1</text></g>\n"
      "<g id='open\n</svg>\n";
  BOOST_TEST_INFO(html);
  BOOST_TEST(html.find(expected) != std::string::npos);
}
