#define BOOST_TEST_MODULE robustness_recording
// Robustness of `align` and `run-one` against recordings a careless user or a real logger
// gives (issue 33, points 3, 5 and 6): a self-contradictory recording is inconsistent
// (exit 3, the reason and the epoch named), a huge or sparse file is refused before it is
// read (exit 2, no output folder), unknown JSON keys are refused, a logger's microsecond
// jitter is accepted and a lost sample is not, a NUL byte in a field is shown in the
// message, and /recording/fnv1a64 is the standard FNV-1a-64.
#include <boost/test/unit_test.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/binary.hpp"
#include "support/recording_cases.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"
#include "trace.hpp"

using namespace platalign;
using namespace platalign::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// The tiny case written to `dir`, and one run of it.
struct Tiny {
  TempDir dir;
  json doc = tiny_baseline_doc();
  Case c = parse_case(doc, "tiny");
  RunResult r = run_alignment(c, c.monte_carlo.seed, 0);
  std::string case_file = dir.write("tiny.json", doc.dump());
  fs::path out = dir.path / "out";
  CliResult align(const std::string& recording, const std::string& env = "") const {
    return run_shell(env + " timeout -k 5 60 " + cli_path() + " align " + recording + " --case " +
                     case_file + " --out " + out.string());
  }
};

json slurp_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

bool has(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

}  // namespace

BOOST_AUTO_TEST_CASE(fnv1a64_is_the_published_function) {
  BOOST_TEST(fnv1a64("") == 0xcbf29ce484222325ull);
  BOOST_TEST(fnv1a64("a") == 0xaf63dc4c8601ec8cull);
  BOOST_TEST(fnv1a64("foobar") == 0x85944171f73967e8ull);
  BOOST_TEST(fnv1a64("bar", fnv1a64("foo")) == fnv1a64("foobar"));  // chunk by chunk
  // /recording/fnv1a64 of `align` is that of the file's bytes.
  Tiny t;
  const std::string text = recording_csv(t.r);
  const CliResult res = t.align(t.dir.write("rec.csv", text));
  BOOST_REQUIRE_MESSAGE(res.status == 0, res.output);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a64(text)));
  const json run = slurp_json(t.out / "run.json");
  BOOST_TEST(run.at("recording").at("fnv1a64") == hex);
  BOOST_TEST(run.at("ok") == true);
  BOOST_TEST(run.at("consistency").at("consistent") == true);
}

BOOST_AUTO_TEST_CASE(contradictory_recordings_are_inconsistent_exit_3) {
  Tiny t;
  BOOST_REQUIRE(t.r.ok);
  const struct {
    Contradiction how;
    const char* name;
  } classes[] = {{Contradiction::kNegatedCommand, "negated"},
                 {Contradiction::kSwappedAxes, "swapped"},
                 {Contradiction::kRadUnderDeg, "rad_under_deg"}};
  for (const auto& k : classes) {
    fs::remove_all(t.out);
    const CliResult res =
        t.align(t.dir.write(std::string(k.name) + ".csv", recording_csv(t.r, k.how)));
    BOOST_TEST(res.status == 3, k.name << ": " << res.output);
    BOOST_TEST(has(res.output, "filter inconsistent with the data: mean normalised innovation"),
               k.name << ": " << res.output);
    BOOST_TEST(has(res.output, "epochs 1-10 (t = 11-20 s)"), k.name << ": " << res.output);
    const json run = slurp_json(t.out / "run.json");
    BOOST_TEST(run.at("ok") == false, k.name);
    const json& cons = run.at("consistency");
    BOOST_TEST(cons.at("consistent") == false, k.name);
    const json& f = cons.at("failures").at(0);
    BOOST_TEST(f.at("test") == "nis", k.name);
    BOOST_TEST(f.at("epoch") == 10, k.name);
    BOOST_TEST(f.at("window").at("first_epoch") == 1, k.name);
    BOOST_TEST(f.at("value").get<double>() > f.at("band").at(1).get<double>(), k.name);
  }
}

BOOST_AUTO_TEST_CASE(run_one_reports_the_consistency_without_truth) {
  Tiny t;
  const CliResult res = run_cli("run-one " + t.case_file + " --run 0 --out " + t.out.string());
  BOOST_REQUIRE_MESSAGE(res.status == 0, res.output);
  const json run = slurp_json(t.out / "run.json");
  BOOST_TEST(run.at("consistency").at("consistent") == true);
  BOOST_TEST(run.at("consistency").at("nis").at("windows") == 3);
  // A filter told of a hundredth of the accelerometer noise the data have (R 0.001 ug for
  // 0.1 ug): its attitude errors stay small, so the truth does not stop the run, but its own
  // innovations are 1e4 times their variance.
  json overconfident = t.doc;
  overconfident["fine"]["R"]["sigma_ug"] = 0.001;
  const std::string file = t.dir.write("overconfident.json", overconfident.dump());
  fs::remove_all(t.out);
  const CliResult bad = run_cli("run-one " + file + " --run 0 --out " + t.out.string());
  BOOST_TEST(bad.status == 3, bad.output);
  BOOST_TEST(has(bad.output, "filter inconsistent with the data"), bad.output);
  BOOST_TEST(slurp_json(t.out / "run.json").at("consistency").at("consistent") == false);
}

BOOST_AUTO_TEST_CASE(a_sparse_or_huge_recording_is_refused_before_it_is_read) {
  Tiny t;
  // 2 GiB of NUL bytes (a sparse file): refused at its first 4 KiB, not read.
  const fs::path sparse = t.dir.path / "sparse.csv";
  { std::ofstream(sparse).put('\0'); }
  fs::resize_file(sparse, 2ull << 30);
  const auto t0 = std::chrono::steady_clock::now();
  CliResult res = t.align(sparse.string());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  BOOST_TEST(res.status == 2, res.output);
  BOOST_TEST(has(res.output, sparse.string() + ": line 1: is longer than 4096 bytes"), res.output);
  BOOST_TEST(s < 5.0);
  BOOST_TEST(!fs::exists(t.out));
  // Valid rows, more than the memory limit (PLATALIGN_MAX_MEMORY_MB, as for `run`) holds.
  std::ostringstream rows;
  rows << "t_s,w_cmd_x_rad_per_s,w_cmd_y_rad_per_s,w_cmd_z_rad_per_s,f_x_mps2,f_y_mps2,f_z_mps2\n";
  for (int k = 1; k <= 200000; ++k) rows << k / 10 << "." << k % 10 << ",0,0,0,0,9.79,0\n";
  const std::string many = t.dir.write("many.csv", rows.str());
  res = t.align(many, "PLATALIGN_MAX_MEMORY_MB=16");
  BOOST_TEST(res.status == 2, res.output);
  BOOST_TEST(has(res.output, many + ": line "), res.output);
  BOOST_TEST(has(res.output, "of memory, above"), res.output);
  BOOST_TEST(!fs::exists(t.out));
  // A JSON recording is held as a document: its size is weighed before it is read.
  const std::string big_json =
      t.dir.write("big.json", "{\"format\": \"platalign-recording/1\", \"pad\": \"" +
                                  std::string(1 << 20, ' ') + "\"}");
  res = t.align(big_json, "PLATALIGN_MAX_MEMORY_MB=16");
  BOOST_TEST(res.status == 2, res.output);
  BOOST_TEST(has(res.output, big_json + ": /: a JSON recording of "), res.output);
  BOOST_TEST(!fs::exists(t.out));
}

BOOST_AUTO_TEST_CASE(unknown_keys_of_a_json_recording_are_refused) {
  Tiny t;
  json trace = build_trace(t.c, t.r);
  json rec = {{"format", "platalign-recording/1"}, {"samples", trace.at("samples")}};
  const std::string good = t.dir.write("good.json", rec.dump());
  CliResult res = t.align(good);
  BOOST_REQUIRE_MESSAGE(res.status == 0, res.output);
  for (const auto& [pointer, name] :
       {std::pair{"/units", "top"}, std::pair{"/samples/temperature_c", "samples"}}) {
    json bad = rec;
    bad[json::json_pointer(pointer)] = 1;
    const std::string file = t.dir.write(std::string(name) + ".json", bad.dump());
    fs::remove_all(t.out);
    res = t.align(file);
    BOOST_TEST(res.status == 2, name << ": " << res.output);
    BOOST_TEST(has(res.output, file + ": " + pointer + ": unknown key (expected one of: "),
               name << ": " << res.output);
    BOOST_TEST(!fs::exists(t.out), name);
  }
  // An exported trace keeps its own keys; one it does not write is refused.
  trace["comment"] = "x";
  const std::string tf = t.dir.write("trace.json", trace.dump());
  res = t.align(tf);
  BOOST_TEST(res.status == 2, res.output);
  BOOST_TEST(has(res.output, tf + ": /comment: unknown key"), res.output);
}

BOOST_AUTO_TEST_CASE(a_loggers_microsecond_jitter_is_accepted_and_a_lost_sample_is_not) {
  // 1 kHz for 10 s coarse + 3 s fine: timestamps rounded to the microsecond with up to
  // +-4 us of jitter (inside the 5 us of max(5 us, 1e-3 T)).
  TempDir dir;
  const json doc =
      tiny_baseline_doc(13.0, {{"timing", {{"torque_period_s", 0.001}, {"filter_period_s", 1.0}}},
                               {"coarse", {{"history_step_s", 1.0}}}});
  const Case c = parse_case(doc, "khz");
  const RunResult r = run_alignment(c, c.monte_carlo.seed, 0);
  BOOST_REQUIRE(r.ok);
  const std::string case_file = dir.write("khz.json", doc.dump());
  auto jittered = [](int k) {
    const long us = 1000L * k + (k * 7919 % 9) - 4;  // -4 ... +4 us
    std::ostringstream s;
    s << us / 1000000 << "." << std::setw(6) << std::setfill('0') << us % 1000000;
    return s.str();
  };
  const std::string out = (dir.path / "out").string();
  const std::string ok_file =
      dir.write("jitter.csv", recording_csv(r, Contradiction::kNone, jittered));
  CliResult res = run_cli("align " + ok_file + " --case " + case_file + " --out " + out);
  BOOST_TEST(res.status == 0, res.output);
  // The same recording with sample 5000 lost: refused, naming its line.
  fs::remove_all(out);
  const std::string gap =
      dir.write("gap.csv", recording_csv(r, Contradiction::kNone, jittered, 5000));
  res = run_cli("align " + gap + " --case " + case_file + " --out " + out);
  BOOST_TEST(res.status == 2, res.output);
  BOOST_TEST(has(res.output, gap + ": line 5001: timestamp 5.000999 s leaves a gap after " +
                                 "4.999001 s; sample 5000 is expected at 5 s"),
             res.output);
  BOOST_TEST(has(res.output, "within 5 us"), res.output);
  BOOST_TEST(!fs::exists(out));
}

BOOST_AUTO_TEST_CASE(a_nul_byte_in_a_field_is_shown_in_the_message) {
  Tiny t;
  // A recording's field.
  std::string text = recording_csv(t.r);
  const std::size_t line3 = text.find('\n', text.find('\n') + 1) + 1;
  text.insert(line3 + 1, std::string("\0x", 2));
  const std::string file = t.dir.write("nul.csv", text);
  CliResult res = t.align(file);
  BOOST_TEST(res.status == 2, res.output);
  BOOST_TEST(has(res.output, "line 3, t_s: is \"0\\0x"), res.output);
  BOOST_TEST(has(res.output, "\", expected a finite number"), res.output);
  // A case's key (a NUL escaped in JSON).
  const std::string case_file = t.dir.write("nul_case.json", R"({"name": "x", "ti\u0000me": 1})");
  res = run_cli("run-one " + case_file + " --out " + t.out.string());
  BOOST_TEST(res.status == 2, res.output);
  BOOST_TEST(has(res.output, "/ti\\0me: unknown key"), res.output);
  BOOST_TEST(!fs::exists(t.out));
}
