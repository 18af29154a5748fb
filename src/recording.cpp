#include "recording.hpp"

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "fine_augmented.hpp"
#include "io/binary.hpp"  // fnv1a64
#include "io/format.hpp"
#include "io/json_reader.hpp"
#include "report.hpp"  // tool_json
#include "units.hpp"

namespace platalign {

using nlohmann::json;

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw InputError(file + ": " + where + ": " + what);
}

std::string read_bytes(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw InputError(file + ": cannot be read");
  return s.str();
}

/// A column's unit suffix and its factor to SI.
struct UnitChoice {
  const char* suffix;
  double si;
};
constexpr std::array<UnitChoice, 2> kRateUnits = {{{"rad_per_s", 1.0}, {"deg_per_s", units::deg}}};
constexpr std::array<UnitChoice, 2> kForceUnits = {{{"mps2", 1.0}, {"g", units::g0}}};

/// The factor of column `name` = stem + unit, or a message naming the column.
template <std::size_t N>
double column_unit(const std::string& file, const std::string& at, int col, const std::string& name,
                   const std::string& stem, const std::array<UnitChoice, N>& choices) {
  std::string allowed;
  for (const UnitChoice& u : choices) {
    if (name == stem + u.suffix) return u.si;
    allowed += (allowed.empty() ? "" : " or ") + stem + u.suffix;
  }
  fail(file, at + ", column " + std::to_string(col + 1),
       "is \"" + name + "\", expected " + allowed + " (the unit is part of the name)");
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : line) {
    if (ch == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (ch != '\r') {
      cur += ch;
    }
  }
  out.push_back(cur);
  for (std::string& s : out) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    s = b == std::string::npos ? "" : s.substr(b, e - b + 1);
  }
  return out;
}

double parse_number(const std::string& file, const std::string& where, const std::string& text) {
  if (text.empty()) fail(file, where, "is empty, expected a number");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  // ERANGE with a finite result is an underflow (1e-310): a number, kept as strtod reads it;
  // strtod's hexadecimal floats are not a CSV number.
  if (end != text.c_str() + text.size() || !std::isfinite(v) ||
      text.find_first_of("xX") != std::string::npos)
    fail(file, where, "is \"" + text + "\", expected a finite number");
  return v;
}

void read_csv(Recording& r, const std::string& text) {
  static const char* const kStems[6] = {"w_cmd_x_", "w_cmd_y_", "w_cmd_z_", "f_x_", "f_y_", "f_z_"};
  std::istringstream in(text);
  std::string line;
  int header_line = 0;
  do {  // blank lines before the header are skipped too
    if (!std::getline(in, line)) fail(r.file, "line 1", "no header line");
    ++header_line;
  } while (line.find_first_not_of(" \t\r") == std::string::npos);
  const std::string at_head = "line " + std::to_string(header_line);
  const std::vector<std::string> head = split_csv(line);
  if (head.size() != 7)
    fail(r.file, at_head,
         "has " + std::to_string(head.size()) +
             " columns, expected 7: t_s, w_cmd_x_rad_per_s, w_cmd_y_rad_per_s, "
             "w_cmd_z_rad_per_s, f_x_mps2, f_y_mps2, f_z_mps2 (docs/recording.md)");
  if (head[0] != "t_s")
    fail(r.file, at_head + ", column 1", "is \"" + head[0] + "\", expected t_s");
  std::array<double, 6> si{};
  for (int i = 0; i < 6; ++i)
    si[i] = i < 3 ? column_unit(r.file, at_head, i + 1, head[i + 1], kStems[i], kRateUnits)
                  : column_unit(r.file, at_head, i + 1, head[i + 1], kStems[i], kForceUnits);
  for (int n = header_line + 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines
    const std::vector<std::string> f = split_csv(line);
    const std::string at = "line " + std::to_string(n);
    if (f.size() != 7) fail(r.file, at, "has " + std::to_string(f.size()) + " fields, expected 7");
    std::array<double, 7> v{};
    for (int i = 0; i < 7; ++i) v[i] = parse_number(r.file, at + ", " + head[i], f[i]);
    r.t_s.push_back(v[0]);
    r.w_cmd_p.emplace_back(v[1] * si[0], v[2] * si[1], v[3] * si[2]);
    r.f_p.emplace_back(v[4] * si[3], v[5] * si[4], v[6] * si[5]);
    r.line.push_back(n);
  }
}

void read_json(Recording& r, const std::string& text) {
  const JsonReader d = parse_json_text(text, r.file);
  if (!d.doc().is_object()) d.fail("", "expected a JSON object");
  const std::string format = d.text("/format");
  if (format == kRecordingFormat) {
    r.form = "recording";
  } else if (format == "platalign-trace/1") {
    r.form = "trace";
  } else {
    d.fail("/format", "is \"" + format + "\", expected \"" + kRecordingFormat +
                          "\" (or an exported trace, \"platalign-trace/1\")");
  }
  const std::size_t K = d.size("/samples/t_s");
  for (const char* key : {"/samples/w_cmd_rad_per_s", "/samples/f_p_mps2"})
    if (d.size(key) != K)
      d.fail(key,
             "has " + std::to_string(d.size(key)) + " rows, /samples/t_s " + std::to_string(K));
  auto vec = [&](const std::string& p) {
    if (d.size(p) != 3) d.fail(p, "expected 3 numbers");
    Vec3 v;
    for (int i = 0; i < 3; ++i) v(i) = d.number(json_child(p, i));
    return v;
  };
  for (std::size_t k = 0; k < K; ++k) {
    r.t_s.push_back(d.number(json_child("/samples/t_s", k)));
    r.w_cmd_p.push_back(vec(json_child("/samples/w_cmd_rad_per_s", k)));
    r.f_p.push_back(vec(json_child("/samples/f_p_mps2", k)));
  }
}

/// Where field `json_key` (t_s, w_cmd_rad_per_s, f_p_mps2) of sample k (0-based) came
/// from, for messages: its CSV line, or its JSON pointer.
std::string sample_at(const Recording& r, std::size_t k, const char* json_key) {
  return r.form == "csv" ? "line " + std::to_string(r.line[k])
                         : std::string("/samples/") + json_key + "/" + std::to_string(k);
}

void check_samples(const Recording& r, double T, double g) {
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    const std::string at = sample_at(r, k, "t_s");
    const double expected = static_cast<double>(k + 1) * T;
    const double t = r.t_s[k];
    if (std::abs(t - expected) > kRecordingTimeTolerance * T) {
      const std::string why =
          k > 0 && t == r.t_s[k - 1]  ? "duplicates the timestamp before it"
          : k > 0 && t < r.t_s[k - 1] ? "goes back from " + format_number(r.t_s[k - 1], 10) + " s"
          : k > 0 && t > expected ? "leaves a gap after " + format_number(r.t_s[k - 1], 10) + " s"
                                  : "is off the sample grid";
      fail(r.file, at,
           "timestamp " + format_number(t, 10) + " s " + why + "; sample " + std::to_string(k + 1) +
               " is expected at " + format_number(expected, 10) +
               " s (k T, T = " + format_number(T, 10) + " s from the case, within " +
               format_number(kRecordingTimeTolerance, 2) + " T)");
    }
    const double w = r.w_cmd_p[k].norm();
    if (w > kRecordingMaxRate_deg_per_s * units::deg)
      fail(r.file, sample_at(r, k, "w_cmd_rad_per_s"),
           "commanded rate " + format_number(w / units::deg, 6) + " deg/s is beyond " +
               format_number(kRecordingMaxRate_deg_per_s, 4) + " deg/s (wrong units?)");
    const double f = r.f_p[k].norm();
    if (std::abs(f / g - 1.0) > kRecordingGravityTolerance)
      fail(r.file, sample_at(r, k, "f_p_mps2"),
           "specific force " + format_number(f, 6) + " m/s^2 is not the site's gravity " +
               format_number(g, 7) + " m/s^2 within " +
               format_number(100 * kRecordingGravityTolerance, 2) +
               " % (a static base; wrong units or a broken axis?)");
  }
}

json mat_json(const Mat3& C) {
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({C(i, 0), C(i, 1), C(i, 2)});
  return rows;
}

json angles_json(const Mat3& C_p_n) {
  const Vec3 a = attitude_angles(C_p_n) / units::deg;
  return {{"roll_deg", a(0)}, {"pitch_deg", a(1)}, {"azimuth_deg", a(2)}};
}

/// The filter's 1-sigma of alpha, beta, gamma (n axes) at one epoch.
/// State i of an epoch's estimate and its 1-sigma: Eq 20's nine from x and P, an
/// augmented one (fine_augmented.hpp) from x_aug and P_full.
double estimate(const FineEpoch& ep, int i) {
  return i < kStates ? ep.x(i) : ep.x_aug(i - kStates);
}
double sigma(const FineEpoch& ep, int i) {
  return std::sqrt(std::max(0.0, i < kStates ? ep.P(i, i) : ep.P_full(i, i)));
}

Vec3 abg_sigma(const FineEpoch& ep) {
  const Mat3 P_n = ep.C_c_n * ep.P.block<3, 3>(kPhi, kPhi) * ep.C_c_n.transpose();
  return P_n.diagonal().cwiseMax(0.0).cwiseSqrt();
}

}  // namespace

Recording load_recording(const std::string& file, double torque_period_s, double g_mps2) {
  Recording r;
  r.file = file;
  std::string text = read_bytes(file);
  r.fnv1a64 = fnv1a64(text);
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a UTF-8 byte-order mark
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first != std::string::npos && (text[first] == '{' || text[first] == '[')) {
    read_json(r, text);
  } else {
    r.form = "csv";
    read_csv(r, text);
  }
  if (r.t_s.empty()) fail(file, r.form == "csv" ? "line 2" : "/samples/t_s", "no samples");
  check_samples(r, torque_period_s, g_mps2);
  return r;
}

AlignedRecording align_recording(const Case& c, const Recording& r) {
  AlignedRecording a;
  Timeline tl = c.timeline();
  const int K = static_cast<int>(r.t_s.size());
  if (K < tl.coarse_periods + tl.periods_per_filter)
    fail(r.file, r.form == "csv" ? "line " + std::to_string(r.line.back()) : "/samples/t_s",
         std::to_string(K) + " samples (" + format_number(K * tl.torque_period_s, 6) +
             " s) are fewer than the case's coarse window and one filter period (" +
             std::to_string(tl.coarse_periods + tl.periods_per_filter) + " samples)");
  tl.fine_epochs = (K - tl.coarse_periods) / tl.periods_per_filter;
  tl.periods = tl.coarse_periods + tl.fine_epochs * tl.periods_per_filter;
  a.unused_samples = K - tl.periods;
  a.meas.timeline = tl;
  a.meas.sample = c.accelerometer.sample;
  a.meas.w_cmd_p.assign(r.w_cmd_p.begin(), r.w_cmd_p.begin() + tl.periods);
  a.meas.f_meas_p.assign(r.f_p.begin(), r.f_p.begin() + tl.periods);
  try {
    a.coarse = coarse_align(CoarseSetup::of(c), a.meas);
  } catch (const AlignmentError& e) {
    a.failure = e.what();
    return a;
  }
  fine_align(FineSetup::of(c), a.meas, a.coarse.C_c_i_end, a.fine);
  if (a.fine.diverged) {
    a.failure = "fine filter diverged: " + a.fine.reason;
    return a;
  }
  a.ok = true;
  return a;
}

Vec3 attitude_angles(const Mat3& C) {
  // C = R_U(a) R_E(p) R_N(r) (n axes N, U, E = 0, 1, 2): C(1,0) = sin p,
  // C(1,1) = cos p cos r, C(1,2) = -cos p sin r, C(0,0) = cos a cos p, C(2,0) = -sin a cos p.
  const double pitch = std::asin(std::clamp(C(1, 0), -1.0, 1.0));
  const double roll = std::atan2(-C(1, 2), C(1, 1));
  const double azimuth = std::atan2(-C(2, 0), C(0, 0));
  return {roll, pitch, azimuth};
}

json build_align_run_json(const Case& c, const std::string& case_file, const Recording& r,
                          const AlignedRecording& a) {
  json j;
  j["schema"] = kAlignRunSchema;
  j["tool"] = tool_json();
  j["case"] = {{"name", c.name}, {"file", case_file}, {"echo", c.echo}};
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(r.fnv1a64));
  j["recording"] = {{"file", r.file},
                    {"form", r.form},
                    {"fnv1a64", hex},
                    {"samples", r.t_s.size()},
                    {"samples_used", a.meas.periods()},
                    {"unused_trailing_samples", a.unused_samples},
                    {"torque_period_s", a.meas.timeline.torque_period_s}};
  j["truth"] = "none: recorded data; the errors against the truth are not known";
  j["ok"] = a.ok;
  j["failure"] = a.failure;
  if (!a.coarse.history_t_s.empty() || a.ok) {
    json hist = json::array();
    for (std::size_t i = 0; i < a.coarse.history_t_s.size(); ++i)
      hist.push_back(
          {{"t_s", a.coarse.history_t_s[i]}, {"C_p_n", mat_json(a.coarse.history_C_p_n[i])}});
    j["coarse"] = {{"t_s", a.meas.timeline.coarse_end_s()},
                   {"solver", c.coarse.solver},
                   {"C_p_n", mat_json(a.coarse.C_p_n_end)},
                   {"attitude", angles_json(a.coarse.C_p_n_end)},
                   {"separation_arcsec", a.coarse.separation_rad / units::arcsec},
                   {"history", hist}};
  }
  json epochs = json::array();
  const FilterLayout layout = FilterLayout::of_kinds(a.fine.augmented_kinds);
  for (const FineEpoch& ep : a.fine.epochs) {
    json e = {{"t_s", ep.t_s}, {"C_p_n", mat_json(ep.C_c_n)}, {"attitude", angles_json(ep.C_c_n)}};
    const Vec3 s = abg_sigma(ep);
    e["filter_sigma"] = {{"alpha_arcsec", s(0) / units::arcsec},
                         {"beta_arcsec", s(1) / units::arcsec},
                         {"gamma_arcsec", s(2) / units::arcsec}};
    for (const StateBlock& b : layout.blocks) {
      if (b.attitude) continue;
      json est = json::array(), sig = json::array();
      for (int i = 0; i < b.size; ++i) {
        est.push_back(estimate(ep, b.offset + i) / b.unit_si);
        sig.push_back(sigma(ep, b.offset + i) / b.unit_si);
      }
      e[std::string(b.id) + "_hat_" + b.unit] = est;
      e[std::string(b.id) + "_sigma_" + b.unit] = sig;
    }
    epochs.push_back(std::move(e));
  }
  j["fine"] = {{"epochs", epochs}};
  return j;
}

std::string build_align_history_csv(const AlignedRecording& a) {
  std::ostringstream csv;
  csv << std::setprecision(15);
  const FilterLayout layout = FilterLayout::of_kinds(a.fine.augmented_kinds);
  csv << "phase_id,t_s,roll_deg,pitch_deg,azimuth_deg";
  for (const StateBlock& b : layout.blocks)
    for (int i = 0; i < b.size; ++i)
      csv << "," << b.id << "_hat_" << component_name(b.size, i) << "_" << b.unit;
  csv << ",sigma_alpha_arcsec,sigma_beta_arcsec,sigma_gamma_arcsec";
  for (const StateBlock& b : layout.blocks)
    if (!b.attitude)
      for (int i = 0; i < b.size; ++i)
        csv << ",sigma_" << b.id << "_" << component_name(b.size, i) << "_" << b.unit;
  csv << "\n";
  auto cell = [&](double v) -> std::ostream& {
    if (std::isnan(v)) return csv << ",nan";
    return csv << "," << v;
  };
  int per_row = 0;
  for (const StateBlock& b : layout.blocks) per_row += b.size + (b.attitude ? 3 : b.size);
  for (std::size_t i = 0; i < a.coarse.history_t_s.size(); ++i) {
    csv << 0 << "," << a.coarse.history_t_s[i];
    const Vec3 ang = attitude_angles(a.coarse.history_C_p_n[i]) / units::deg;
    for (int k = 0; k < 3; ++k) cell(ang(k));
    for (int k = 0; k < per_row; ++k) csv << ",nan";
    csv << "\n";
  }
  for (const FineEpoch& ep : a.fine.epochs) {
    csv << 1 << "," << ep.t_s;
    const Vec3 ang = attitude_angles(ep.C_c_n) / units::deg;
    for (int k = 0; k < 3; ++k) cell(ang(k));
    for (const StateBlock& b : layout.blocks)
      for (int i = 0; i < b.size; ++i) cell(estimate(ep, b.offset + i) / b.unit_si);
    const Vec3 s = abg_sigma(ep);
    for (int k = 0; k < 3; ++k) cell(s(k) / units::arcsec);
    for (const StateBlock& b : layout.blocks)
      if (!b.attitude)
        for (int i = 0; i < b.size; ++i) cell(sigma(ep, b.offset + i) / b.unit_si);
    csv << "\n";
  }
  return csv.str();
}

}  // namespace platalign
