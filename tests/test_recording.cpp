#define BOOST_TEST_MODULE recording
// Unit tests of src/recording.hpp: recorded data aligned through `align` gives the
// attitudes of the simulated run it came from (an exported trace, and the same samples as
// CSV in other units), and every malformed recording is bad input naming the line.
#include <boost/test/unit_test.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "alignment.hpp"
#include "recording.hpp"
#include "support/run_cli.hpp"
#include "support/temp_dir.hpp"
#include "trace.hpp"
#include "units.hpp"

using namespace platalign;
using namespace platalign::test;
namespace u = units;
using nlohmann::json;

namespace {

std::string case_path(const char* name) {
  return std::string(PLATALIGN_SOURCE_DIR) + "/cases/" + name + ".json";
}

/// The rotation angle between two attitudes, arcsec.
double angle_arcsec(const Mat3& a, const Mat3& b) {
  return log_so3(a * b.transpose()).norm() / u::arcsec;
}

Mat3 mat(const json& rows) {
  Mat3 C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C(i, j) = rows.at(i).at(j).get<double>();
  return C;
}

/// The samples of a run as CSV: rates in deg/s, specific force in g (converted back by
/// the reader), 17 significant digits.
std::string csv_of(const RunResult& r, int drop_row = -1) {
  std::ostringstream s;
  s << std::setprecision(17);
  s << "t_s,w_cmd_x_deg_per_s,w_cmd_y_deg_per_s,w_cmd_z_deg_per_s,f_x_g,f_y_g,f_z_g\n";
  for (int k = 0; k < r.sim.periods(); ++k) {
    if (k == drop_row) continue;
    const Vec3 w = r.sim.meas.w_cmd_p[k] / u::deg, f = r.sim.meas.f_meas_p[k] / u::g0;
    s << r.sim.meas.timeline.t(k + 1) << "," << w.x() << "," << w.y() << "," << w.z() << ","
      << f.x() << "," << f.y() << "," << f.z() << "\n";
  }
  return s.str();
}

struct Fixture {
  Case c = load_case(case_path("paper_baseline"));
  RunResult r = run_alignment(c, c.monte_carlo.seed, 3);
  double g = c.gravity.magnitude(c.site);
};

}  // namespace

BOOST_AUTO_TEST_CASE(attitude_angles_invert_the_initial_attitude) {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> any(-3.1, 3.1), tilt(-1.5, 1.5);
  for (int i = 0; i < 200; ++i) {
    const Vec3 a(any(gen), tilt(gen), any(gen));
    const Vec3 back = attitude_angles(initial_attitude(a(0), a(1), a(2)));
    BOOST_TEST((back - a).cwiseAbs().maxCoeff() < 1e-12, a.transpose()
                                                             << " -> " << back.transpose());
  }
}

BOOST_FIXTURE_TEST_CASE(an_exported_trace_aligns_to_the_attitudes_of_its_run, Fixture) {
  BOOST_REQUIRE(r.ok);
  TempDir tmp;
  const std::string file = tmp.write("trace.json", build_trace(c, r).dump());
  const Recording rec = load_recording(file, c.timing.torque_period_s, g);
  BOOST_TEST(rec.form == "trace");
  const AlignedRecording a = align_recording(c, rec);
  BOOST_REQUIRE(a.ok);
  BOOST_TEST(a.unused_samples == 0);
  BOOST_TEST(angle_arcsec(a.coarse.C_p_n_end, r.coarse.C_p_n_end) <= 1e-9);
  BOOST_REQUIRE(a.fine.epochs.size() == r.fine.epochs.size());
  double worst = 0.0;
  for (std::size_t e = 0; e < a.fine.epochs.size(); ++e) {
    worst = std::max(worst, angle_arcsec(a.fine.epochs[e].C_c_n, r.fine.epochs[e].C_c_n));
    BOOST_TEST(a.fine.epochs[e].t_s == r.fine.epochs[e].t_s);
  }
  BOOST_TEST(worst <= 1e-9);
}

BOOST_FIXTURE_TEST_CASE(the_same_samples_as_csv_in_other_units_align_the_same, Fixture) {
  TempDir tmp;
  const Recording rec =
      load_recording(tmp.write("rec.csv", csv_of(r)), c.timing.torque_period_s, g);
  BOOST_TEST(rec.form == "csv");
  BOOST_TEST(rec.t_s.size() == static_cast<std::size_t>(r.sim.periods()));
  const AlignedRecording a = align_recording(c, rec);
  BOOST_REQUIRE(a.ok);
  double worst = angle_arcsec(a.coarse.C_p_n_end, r.coarse.C_p_n_end);
  for (std::size_t e = 0; e < a.fine.epochs.size(); ++e)
    worst = std::max(worst, angle_arcsec(a.fine.epochs[e].C_c_n, r.fine.epochs[e].C_c_n));
  // The unit conversions round each value at ~2e-16 relative; the coarse azimuth comes from
  // the gravity directions' separation (earth rotation over the window, ~7e-4 rad), which
  // divides that rounding: the attitudes agree to 10 x 2.2e-16 / separation (~6e-7").
  const double bound = 10 * 2.2e-16 / r.coarse.separation_rad / u::arcsec;
  BOOST_TEST(worst <= bound);
  BOOST_TEST(bound < 1e-5);
  // In SI units, 17 digits read back exactly: the attitudes of the run, <= 1e-9".
  std::string si = csv_of(r);
  {
    std::ostringstream s2;
    s2 << std::setprecision(17);
    s2 << "t_s,w_cmd_x_rad_per_s,w_cmd_y_rad_per_s,w_cmd_z_rad_per_s,f_x_mps2,f_y_mps2,f_z_mps2\n";
    for (int k = 0; k < r.sim.periods(); ++k) {
      const Vec3& w = r.sim.meas.w_cmd_p[k];
      const Vec3& f = r.sim.meas.f_meas_p[k];
      s2 << r.sim.meas.timeline.t(k + 1) << "," << w.x() << "," << w.y() << "," << w.z() << ","
         << f.x() << "," << f.y() << "," << f.z() << "\n";
    }
    si = s2.str();
  }
  const AlignedRecording exact =
      align_recording(c, load_recording(tmp.write("si.csv", si), c.timing.torque_period_s, g));
  BOOST_REQUIRE(exact.ok);
  double worst_si = angle_arcsec(exact.coarse.C_p_n_end, r.coarse.C_p_n_end);
  for (std::size_t e = 0; e < exact.fine.epochs.size(); ++e)
    worst_si = std::max(worst_si, angle_arcsec(exact.fine.epochs[e].C_c_n, r.fine.epochs[e].C_c_n));
  BOOST_TEST(worst_si <= 1e-9);
  // A recording that stops inside a filter period: its trailing samples are counted, not used.
  std::string text = csv_of(r);
  for (int cut = 0; cut < 4; ++cut) text.erase(text.rfind('\n', text.size() - 2) + 1);
  const AlignedRecording cut =
      align_recording(c, load_recording(tmp.write("cut.csv", text), c.timing.torque_period_s, g));
  BOOST_TEST(cut.unused_samples == 6);
  BOOST_TEST(cut.fine.epochs.size() + 1 == r.fine.epochs.size());
}

BOOST_FIXTURE_TEST_CASE(command_writes_run_json_and_history_without_truth, Fixture) {
  TempDir tmp;
  const std::string trace = (tmp.path / "trace.json").string();
  BOOST_REQUIRE(
      cli_status("export-trace " + case_path("paper_baseline") + " --run 3 --out " + trace) == 0);
  const std::string out = (tmp.path / "aligned").string();
  const CliResult res =
      run_cli("align " + trace + " --case " + case_path("paper_baseline") + " --out " + out);
  BOOST_REQUIRE_MESSAGE(res.status == 0, res.output);
  std::ifstream tin(trace), rin(out + "/run.json");
  const json t = json::parse(tin), j = json::parse(rin);
  BOOST_TEST(j.at("schema") == kAlignRunSchema);
  BOOST_TEST(j.at("recording").at("form") == "trace");
  BOOST_TEST(j.dump().find("_error_") == std::string::npos);  // no truth, no errors
  const json& ep = j.at("fine").at("epochs");
  BOOST_REQUIRE(ep.size() == t.at("cpp").at("fine_C_c_n").size());
  double worst = angle_arcsec(mat(j.at("coarse").at("C_p_n")), mat(t.at("cpp").at("coarse_C_p_n")));
  for (std::size_t e = 0; e < ep.size(); ++e)
    worst =
        std::max(worst, angle_arcsec(mat(ep[e].at("C_p_n")), mat(t.at("cpp").at("fine_C_c_n")[e])));
  BOOST_TEST(worst <= 1e-9);
  std::ifstream hin(out + "/history.csv");
  std::string head;
  std::getline(hin, head);
  BOOST_TEST(head.rfind("phase_id,t_s,roll_deg,pitch_deg,azimuth_deg,", 0) == 0);
  std::size_t rows = 0;
  for (std::string l; std::getline(hin, l);) ++rows;
  BOOST_TEST(rows == r.coarse.history_t_s.size() + r.fine.epochs.size());
}

BOOST_FIXTURE_TEST_CASE(malformed_recordings_are_bad_input_naming_the_line, Fixture) {
  TempDir tmp;
  const std::string good = csv_of(r);
  std::vector<std::string> lines;
  {
    std::istringstream in(good);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& l : v) s += l + "\n";
    return s;
  };
  struct Bad {
    const char* name;
    std::string text;
    std::string expect;  ///< in the message
  };
  std::vector<Bad> bad;
  bad.push_back({"gap", csv_of(r, 40), "line 42: timestamp 4.2 s leaves a gap after 4 s"});
  {
    auto v = lines;
    v.insert(v.begin() + 21, v[20]);
    bad.push_back(
        {"duplicate", join(v), "line 22: timestamp 2 s duplicates the timestamp before it"});
  }
  {
    auto v = lines;
    std::swap(v[30], v[31]);
    bad.push_back({"swapped", join(v), "line 31: timestamp 3.1 s leaves a gap"});
  }
  {
    auto v = lines;
    v[31] = v[29];
    bad.push_back({"backwards", join(v), "line 32: timestamp 2.9 s goes back from 3 s"});
  }
  {
    auto v = lines;
    v[0] = "t_s,w_cmd_x_rpm,w_cmd_y_deg_per_s,w_cmd_z_deg_per_s,f_x_g,f_y_g,f_z_g";
    bad.push_back(
        {"unit", join(v),
         "line 1, column 2: is \"w_cmd_x_rpm\", expected w_cmd_x_rad_per_s or w_cmd_x_deg_per_s"});
  }
  {
    auto v = lines;
    v[0] = "t_s,w_cmd_x_deg_per_s,w_cmd_y_deg_per_s,w_cmd_z_deg_per_s,f_x_mps2,f_y_mps2,f_z_mps2";
    bad.push_back({"g_as_mps2", join(v), "line 2: specific force"});
  }
  {
    auto v = lines;
    v[5] = v[5].substr(0, v[5].rfind(',')) + ",abc";
    bad.push_back({"text", join(v), "line 6, f_z_g: is \"abc\", expected a finite number"});
  }
  {
    auto v = lines;
    v[7] += ",1";
    bad.push_back({"fields", join(v), "line 8: has 8 fields, expected 7"});
  }
  bad.push_back(
      {"short", join({lines.begin(), lines.begin() + 50}), "fewer than the case's coarse window"});
  bad.push_back(
      {"format", R"({"format": "platalign-other/1"})", "/format: is \"platalign-other/1\""});
  for (const Bad& b : bad) {
    const std::string file =
        tmp.write(std::string(b.name) + (b.text[0] == '{' ? ".json" : ".csv"), b.text);
    const std::string out = (tmp.path / (std::string("out_") + b.name)).string();
    const CliResult res =
        run_cli("align " + file + " --case " + case_path("paper_baseline") + " --out " + out);
    BOOST_TEST(res.status == 2, b.name << ": " << res.output);
    BOOST_TEST(res.output.find(file + ": ") != std::string::npos, b.name << ": " << res.output);
    BOOST_TEST(res.output.find(b.expect) != std::string::npos, b.name << ": " << res.output);
    BOOST_TEST(!std::filesystem::exists(out), b.name);
  }
}

BOOST_FIXTURE_TEST_CASE(messages_name_the_real_line_and_field, Fixture) {
  TempDir tmp;
  std::vector<std::string> lines;
  {
    std::istringstream in(csv_of(r));
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  // Blank lines before the header and among the rows are skipped, and counted in the
  // line numbers; a byte-order mark (a spreadsheet's "CSV UTF-8") is not part of t_s.
  std::string text = "\xEF\xBB\xBF\n";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    text += (i == 63 ? std::string("9.9") + lines[i].substr(lines[i].find(',')) : lines[i]) + "\n";
    if (i == 50) text += "\n \n";
  }
  // file line: 1 blank, 2 header, data row k at line k + 2 up to k = 50, then +2.
  const std::string file = tmp.write("blank.csv", text);
  try {
    (void)load_recording(file, c.timing.torque_period_s, g);
    BOOST_ERROR("a gap was accepted");
  } catch (const InputError& e) {
    BOOST_TEST(std::string(e.what()).find(file + ": line 67: timestamp 9.9 s") == 0, e.what());
  }
  // In JSON, the field at fault is named by its pointer.
  json trace = build_trace(c, r);
  trace["samples"]["f_p_mps2"][10] = {0.0, 0.0, 0.0};
  const std::string jf = tmp.write("dead.json", trace.dump());
  try {
    (void)load_recording(jf, c.timing.torque_period_s, g);
    BOOST_ERROR("a dead accelerometer was accepted");
  } catch (const InputError& e) {
    BOOST_TEST(std::string(e.what()).find(jf + ": /samples/f_p_mps2/10: specific force 0") == 0,
               e.what());
  }
}

// The augmented filter (fine_augmented.hpp) on recorded data: an exported run of
// full_error_model_augmented aligned through `align` gives its attitudes and its sensor-
// error estimates bit for bit, and run.json carries each block's estimate and sigma.
BOOST_AUTO_TEST_CASE(an_augmented_case_aligns_a_trace_with_its_sensor_error_estimates) {
  const Case c = load_case(case_path("full_error_model_augmented"));
  const RunResult r = run_alignment(c, c.monte_carlo.seed, 1);
  BOOST_REQUIRE(r.ok);
  TempDir tmp;
  const std::string file = tmp.write("trace.json", build_trace(c, r).dump());
  const Recording rec = load_recording(file, c.timing.torque_period_s, c.gravity.magnitude(c.site));
  const AlignedRecording a = align_recording(c, rec);
  BOOST_REQUIRE(a.ok);
  BOOST_REQUIRE(a.fine.epochs.size() == r.fine.epochs.size());
  for (std::size_t e = 0; e < a.fine.epochs.size(); ++e) {
    BOOST_TEST((a.fine.epochs[e].C_c_n - r.fine.epochs[e].C_c_n).cwiseAbs().maxCoeff() == 0.0);
    BOOST_TEST((a.fine.epochs[e].x_aug - r.fine.epochs[e].x_aug).cwiseAbs().maxCoeff() == 0.0);
  }
  const json run = build_align_run_json(c, case_path("full_error_model_augmented"), rec, a);
  const json& last = run.at("fine").at("epochs").back();
  BOOST_TEST(last.at("torquer_scale_factor_hat_ppm").size() == 3u);
  BOOST_TEST(last.at("acc_misalignment_sigma_arcsec").size() == 6u);
  BOOST_TEST(last.at("torquer_scale_factor_sigma_ppm").at(1).get<double>() < 10.0);  // prior 10
  const std::string csv = build_align_history_csv(a);
  BOOST_TEST(csv.find(",g_sensitive_drift_hat_zz_deg_per_h_per_g,") != std::string::npos);
}
