#define BOOST_TEST_MODULE robustness
// Robustness suite (ctest label `robustness`): every field of the baseline case, merged
// with the defaults so that no key is left out, is mutated in turn — type changes,
// overflowing (1e400), huge, tiny, negative and zero numbers, wrong vector lengths,
// deletions — and `platalign run` is started on each mutant. For every one:
//   * the exit status is 0, 1 or 2: never 3 (internal error), a signal or a time-out;
//   * on exit 2 the one message names the file and a key path, and for a local type
//     error the mutated key (or its parent) itself;
//   * on exit 2 nothing is written; on 0/1 report.json is;
//   * it finishes within a bound (kTimeout).
#include <boost/test/unit_test.hpp>
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "case.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"

using namespace platalign;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr int kTimeoutS = 60;  ///< per mutant; the baseline case with --runs 1 takes ~0.05 s

/// A mutated case document: `text` is written as it is (it may hold 1e400, which JSON
/// values cannot), `pointer` the key that was changed.
struct Mutant {
  std::string pointer;
  std::string what;
  std::string text;
  bool local_type_error = false;  ///< a wrong JSON type: the loader must name this key
};

const char* const kHuge = "\"__PLATALIGN_1E400__\"";

std::string dump_with_huge(const json& doc) {
  std::string t = doc.dump(1);
  const std::string mark = kHuge;
  for (std::size_t at = t.find(mark); at != std::string::npos; at = t.find(mark))
    t.replace(at, mark.size(), "1e400");
  return t;
}

void add(std::vector<Mutant>& out, const json& root, const std::string& ptr,
         const std::string& what, const std::function<void(json&)>& change,
         bool local_type_error = false) {
  json doc = root;
  json& node = doc.at(json::json_pointer(ptr));
  change(node);
  out.push_back({ptr, what, dump_with_huge(doc), local_type_error});
}

void add_deletion(std::vector<Mutant>& out, const json& root, const std::string& ptr) {
  json doc = root;
  const json::json_pointer p(ptr);
  json& parent = doc.at(p.parent_pointer());
  if (parent.is_object())
    parent.erase(p.back());
  else
    parent.erase(static_cast<std::size_t>(std::stoul(p.back())));
  out.push_back({ptr, "deleted", dump_with_huge(doc), false});
}

/// Every mutation of every node below `ptr`.
void mutate(std::vector<Mutant>& out, const json& root, const json& node, const std::string& ptr) {
  if (!ptr.empty()) add_deletion(out, root, ptr);
  if (node.is_object()) {
    if (!ptr.empty()) {
      add(
          out, root, ptr, "object -> array", [](json& n) { n = json::array(); }, true);
      add(
          out, root, ptr, "object -> string", [](json& n) { n = "x"; }, true);
    }
    for (auto it = node.begin(); it != node.end(); ++it)
      mutate(out, root, it.value(), ptr + "/" + it.key());
    if (!ptr.empty()) add(out, root, ptr, "unknown key", [](json& n) { n["no_such_key"] = 1; });
    return;
  }
  if (node.is_array()) {
    add(
        out, root, ptr, "array -> string", [](json& n) { n = "x"; }, true);
    if (!node.empty())
      add(out, root, ptr, "one element fewer", [](json& n) { n.erase(n.size() - 1); });
    add(out, root, ptr, "one element more",
        [](json& n) { n.push_back(n.empty() ? json(1) : n.back()); });
    add(out, root, ptr, "empty", [](json& n) { n = json::array(); });
    for (std::size_t i = 0; i < node.size(); ++i)
      mutate(out, root, node[i], ptr + "/" + std::to_string(i));
    return;
  }
  if (node.is_number()) {
    const double v = node.get<double>();
    add(
        out, root, ptr, "number -> string", [](json& n) { n = "12"; }, true);
    add(
        out, root, ptr, "number -> bool", [](json& n) { n = true; }, true);
    add(out, root, ptr, "number -> null", [](json& n) { n = nullptr; });
    add(out, root, ptr, "1e400", [](json& n) { n = json::parse(kHuge); });
    add(out, root, ptr, "-1e400", [](json& n) { n = "__neg__"; });
    add(out, root, ptr, "1e300", [](json& n) { n = 1e300; });
    add(out, root, ptr, "-1e300", [](json& n) { n = -1e300; });
    add(out, root, ptr, "1e-300", [](json& n) { n = 1e-300; });
    add(out, root, ptr, "zero", [](json& n) { n = n.is_number_integer() ? json(0) : json(0.0); });
    add(out, root, ptr, "negated", [v](json& n) {
      n = n.is_number_integer() ? json(-n.get<long long>() - 1) : json(-v - 1.0);
    });
    add(out, root, ptr, "x 1e6", [v](json& n) {
      n = n.is_number_integer() ? json(n.get<long long>() * 1000000 + 1) : json(v * 1e6 + 1.0);
    });
    if (node.is_number_integer()) add(out, root, ptr, "integer -> 1.5", [](json& n) { n = 1.5; });
    return;
  }
  if (node.is_string()) {
    add(
        out, root, ptr, "string -> number", [](json& n) { n = 5; }, true);
    add(out, root, ptr, "empty string", [](json& n) { n = ""; });
    add(out, root, ptr, "unknown value", [](json& n) { n = "zz_unknown/.."; });
    return;
  }
  if (node.is_boolean()) {
    add(
        out, root, ptr, "bool -> number", [](json& n) { n = 1; }, true);
    add(
        out, root, ptr, "bool -> string", [](json& n) { n = "true"; }, true);
    return;
  }
  // null (a field left to its default, e.g. a two-epoch time): give it a value of each kind
  add(out, root, ptr, "null -> string", [](json& n) { n = "x"; });
  add(out, root, ptr, "null -> 1e300", [](json& n) { n = 1e300; });
  add(out, root, ptr, "null -> -1", [](json& n) { n = -1; });
}

std::vector<Mutant> mutants() {
  const Case c = load_case(PLATALIGN_SOURCE_DIR "/cases/paper_baseline.json");
  std::vector<Mutant> out;
  mutate(out, c.echo, c.echo, "");
  for (Mutant& m : out) {  // the negative overflow marker
    const std::string neg = "\"__neg__\"";
    for (std::size_t at = m.text.find(neg); at != std::string::npos; at = m.text.find(neg))
      m.text.replace(at, neg.size(), "-1e400");
  }
  return out;
}

/// Does `output` name `pointer` or one of its ancestors (not the root)?
bool names_key_or_parent(const std::string& output, std::string pointer) {
  while (!pointer.empty()) {
    if (output.find(pointer + ":") != std::string::npos ||
        output.find(pointer + " ") != std::string::npos)
      return true;
    pointer = pointer.substr(0, pointer.rfind('/'));
  }
  return false;
}

}  // namespace

BOOST_AUTO_TEST_CASE(every_field_mutated) {
  const std::vector<Mutant> all = mutants();
  BOOST_TEST_MESSAGE(all.size() << " mutants of the baseline case");
  BOOST_REQUIRE(all.size() > 500u);
  test::TempDir dir("platalign_robust_");
  int by_status[4] = {0, 0, 0, 0};
  double worst_s = 0.0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const Mutant& m = all[i];
    const std::string stem = std::to_string(i);  // (one string: GCC 12 warns falsely on "m" + ...)
    const std::string file = dir.write(stem + ".json", m.text);
    const fs::path out = dir.path / (stem + ".out");
    const auto t0 = std::chrono::steady_clock::now();
    const test::CliResult r = test::run_cli_with_timeout(
        "run " + file + " --runs 1 --threads 1 --no-html --quiet --out " + out.string(), kTimeoutS);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    worst_s = std::max(worst_s, s);
    const std::string label = m.pointer + " (" + m.what + ")";
    BOOST_TEST((r.status >= 0 && r.status <= 2),
               label << ": exit status " << r.status << ": " << r.output);
    if (r.status >= 0 && r.status <= 2) ++by_status[r.status];
    if (r.status == 2) {
      BOOST_TEST(r.output.find(file + ": /") != std::string::npos,
                 label << ": file and key not named: " << r.output);
      if (m.local_type_error)
        BOOST_TEST(names_key_or_parent(r.output, m.pointer),
                   label << ": the key is not named: " << r.output);
      BOOST_TEST(!fs::exists(out), label << ": exit 2 but " << out << " was written");
    } else if (r.status == 0 || r.status == 1) {
      BOOST_TEST(fs::exists(out / "report.json"),
                 label << ": exit " << r.status << " without report.json");
    }
    fs::remove_all(out);
    fs::remove(file);
  }
  BOOST_TEST_MESSAGE("exit 0: " << by_status[0] << ", exit 1: " << by_status[1] << ", exit 2: "
                                << by_status[2] << "; slowest mutant " << worst_s << " s");
  BOOST_TEST(by_status[2] > 0);  // the suite rejects something: it can fail
  BOOST_TEST(by_status[0] > 0);  // and accepts something: the harness runs
}
