#include "recording.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "fine_augmented.hpp"
#include "io/binary.hpp"  // fnv1a64
#include "io/format.hpp"
#include "io/json_reader.hpp"
#include "montecarlo.hpp"  // monte_carlo_memory_limit
#include "report.hpp"      // tool_json
#include "units.hpp"

namespace platalign {

using nlohmann::json;

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw InputError(file + ": " + where + ": " + what);
}

/// The file read in chunks: whole lines (up to kRecordingMaxLineBytes) for the CSV reader,
/// or everything for the JSON one; the FNV-1a of every byte read.
class ChunkReader {
 public:
  explicit ChunkReader(const std::string& file) : file_(file), in_(file, std::ios::binary) {
    if (!in_) throw InputError(file + ": cannot be read");
  }
  /// The next line without its '\n' (false at the end); line_ counts them.
  bool line(std::string& out) {
    out.clear();
    for (;;) {
      if (pos_ == buf_.size() && !fill()) {
        if (out.empty() && !partial_) return false;
        partial_ = false;
        ++line_;
        return true;
      }
      const auto nl = buf_.find('\n', pos_);
      const std::size_t end = nl == std::string::npos ? buf_.size() : nl;
      if (out.size() + (end - pos_) > kRecordingMaxLineBytes)
        fail(file_, "line " + std::to_string(line_ + 1),
             "is longer than " + std::to_string(kRecordingMaxLineBytes) +
                 " bytes: not a recording's row (a binary or damaged file?)");
      out.append(buf_, pos_, end - pos_);
      partial_ = true;
      if (nl == std::string::npos) {
        pos_ = buf_.size();
        continue;
      }
      pos_ = nl + 1;
      partial_ = false;
      ++line_;
      return true;
    }
  }
  /// The rest of the file (after what line() returned).
  std::string rest() {
    std::string out = buf_.substr(pos_);
    pos_ = buf_.size();
    while (fill()) {
      out += buf_;
      pos_ = buf_.size();
    }
    return out;
  }
  /// The first bytes, not consumed (to tell the form).
  const std::string& peek() {
    if (pos_ == buf_.size()) fill();
    return buf_;
  }
  int line_number() const { return line_; }
  std::uint64_t hash() const { return hash_; }

 private:
  bool fill() {
    buf_.resize(1 << 16);
    in_.read(buf_.data(), static_cast<std::streamsize>(buf_.size()));
    buf_.resize(static_cast<std::size_t>(in_.gcount()));
    if (in_.bad()) throw InputError(file_ + ": cannot be read");
    pos_ = 0;
    hash_ = fnv1a64(buf_, hash_);
    return !buf_.empty();
  }
  std::string file_;
  std::ifstream in_;
  std::string buf_;
  std::size_t pos_ = 0;
  bool partial_ = false;
  int line_ = 0;
  std::uint64_t hash_ = kFnv1a64OffsetBasis;
};

std::string gib(double bytes) {
  return format_number(bytes / (1024.0 * 1024.0 * 1024.0), 3) + " GiB";
}

std::string limit_text(std::uint64_t limit) {
  return gib(static_cast<double>(limit)) + (std::getenv("PLATALIGN_MAX_MEMORY_MB")
                                                ? " (PLATALIGN_MAX_MEMORY_MB)"
                                                : " (physical memory)");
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

void read_csv(Recording& r, ChunkReader& in, std::uint64_t limit) {
  static const char* const kStems[6] = {"w_cmd_x_", "w_cmd_y_", "w_cmd_z_", "f_x_", "f_y_", "f_z_"};
  std::string line;
  do {  // blank lines before the header are skipped too
    if (!in.line(line)) fail(r.file, "line 1", "no header line");
    if (in.line_number() == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0)
      line.erase(0, 3);  // a UTF-8 byte-order mark
  } while (line.find_first_not_of(" \t\r") == std::string::npos);
  const int header_line = in.line_number();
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
  while (in.line(line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines
    const std::vector<std::string> f = split_csv(line);
    const std::string at = "line " + std::to_string(in.line_number());
    if (f.size() != 7) fail(r.file, at, "has " + std::to_string(f.size()) + " fields, expected 7");
    std::array<double, 7> v{};
    for (int i = 0; i < 7; ++i) v[i] = parse_number(r.file, at + ", " + head[i], f[i]);
    if (r.t_s.size() == r.t_s.capacity()) {
      // Before the vectors grow: the samples read so far, doubled, must fit (the estimate of
      // the whole alignment follows in align_recording, with the case's filter period).
      const double need = 2.0 * static_cast<double>(r.t_s.size() + 1) * kRecordingBytesPerSample;
      if (need > static_cast<double>(limit))
        fail(r.file, at,
             "the recording holds more than " + std::to_string(r.t_s.size()) +
                 " samples: reading it needs more than " + gib(need) + " of memory, above " +
                 limit_text(limit));
    }
    r.t_s.push_back(v[0]);
    r.w_cmd_p.emplace_back(v[1] * si[0], v[2] * si[1], v[3] * si[2]);
    r.f_p.emplace_back(v[4] * si[3], v[5] * si[4], v[6] * si[5]);
    r.line.push_back(in.line_number());
  }
}

/// The keys a JSON recording may hold (an exported trace: those trace.cpp writes, its
/// truth and results being ignored); any other is refused, as in a case file.
const std::vector<std::string> kRecordingKeys = {"format", "samples"};
const std::vector<std::string> kTraceKeys = {
    "format",        "case_name",       "seed",          "run_index", "site", "timing", "samples",
    "accelerometer", "coarse_settings", "fine_settings", "truth",     "cpp"};
const std::vector<std::string> kSampleKeys = {"t_s", "w_cmd_rad_per_s", "f_p_mps2"};

void refuse_unknown_keys(const JsonReader& d, const std::string& at,
                         const std::vector<std::string>& allowed) {
  for (auto it = d.at(at).begin(); it != d.at(at).end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
    std::string list;
    for (const std::string& k : allowed) list += (list.empty() ? "" : ", ") + k;
    d.fail(json_child(at, it.key()), "unknown key (expected one of: " + list + ")");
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
  refuse_unknown_keys(d, "", r.form == "recording" ? kRecordingKeys : kTraceKeys);
  if (!d.at("/samples").is_object()) d.fail("/samples", "expected an object");
  refuse_unknown_keys(d, "/samples", kSampleKeys);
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
  const double tol_s = recording_time_tolerance_s(T);
  for (std::size_t k = 0; k < r.t_s.size(); ++k) {
    const std::string at = sample_at(r, k, "t_s");
    const double expected = static_cast<double>(k + 1) * T;
    const double t = r.t_s[k];
    if (std::abs(t - expected) > tol_s) {
      const std::string why =
          k > 0 && t == r.t_s[k - 1]  ? "duplicates the timestamp before it"
          : k > 0 && t < r.t_s[k - 1] ? "goes back from " + format_number(r.t_s[k - 1], 10) + " s"
          : k > 0 && t > expected ? "leaves a gap after " + format_number(r.t_s[k - 1], 10) + " s"
                                  : "is off the sample grid";
      fail(r.file, at,
           "timestamp " + format_number(t, 10) + " s " + why + "; sample " + std::to_string(k + 1) +
               " is expected at " + format_number(expected, 10) +
               " s (k T, T = " + format_number(T, 10) + " s from the case, within " +
               format_number(tol_s * 1e6, 4) + " us: max(5 us, 1e-3 T))");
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
  const std::uint64_t limit = monte_carlo_memory_limit();
  std::error_code ec;
  const std::uintmax_t bytes = std::filesystem::file_size(file, ec);  // not for a pipe
  ChunkReader in(file);
  const std::string& head = in.peek();
  std::size_t first = head.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
  first = head.find_first_not_of(" \t\r\n", first);
  if (first != std::string::npos && (head[first] == '{' || head[first] == '[')) {
    // A JSON recording is parsed as a document (up to kRecordingJsonBytesPerByte of memory per
    // byte of text): refused from its size before it is read. CSV is streamed.
    const double need = static_cast<double>(ec ? 0 : bytes) * (1.0 + kRecordingJsonBytesPerByte);
    if (need > static_cast<double>(limit))
      fail(file, "/",
           "a JSON recording of " + std::to_string(bytes) + " bytes needs up to " + gib(need) +
               " of memory to parse, above " + limit_text(limit) +
               "; give large recordings as CSV (read as a stream)");
    std::string text = in.rest();
    if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);  // a UTF-8 byte-order mark
    read_json(r, text);
  } else {
    r.form = "csv";
    read_csv(r, in, limit);
  }
  r.fnv1a64 = in.hash();
  if (r.t_s.empty()) fail(file, r.form == "csv" ? "line 2" : "/samples/t_s", "no samples");
  check_samples(r, torque_period_s, g_mps2);
  return r;
}

std::uint64_t align_memory_bytes(const Case& c, std::size_t samples) {
  const Timeline tl = c.timeline();
  const int n = c.fine.states();
  const double epochs = static_cast<double>(samples) / std::max(1, tl.periods_per_filter) + 1.0;
  const double per_epoch =
      kAlignBytesPerEpoch + (n > kStates ? 8.0 * n * (n + 1) : 0.0) + kAlignBytesPerEpochState * n;
  return static_cast<std::uint64_t>(static_cast<double>(samples) * kAlignBytesPerSample +
                                    epochs * per_epoch);
}

AlignedRecording align_recording(const Case& c, const Recording& r) {
  AlignedRecording a;
  Timeline tl = c.timeline();
  const std::uint64_t need = align_memory_bytes(c, r.t_s.size()),
                      limit = monte_carlo_memory_limit();
  if (need > limit)
    fail(r.file, r.form == "csv" ? "line " + std::to_string(r.line.back()) : "/samples/t_s",
         std::to_string(r.t_s.size()) +
             " samples: aligning them with the case's filter period "
             "and writing the outputs needs an estimated " +
             gib(static_cast<double>(need)) + " of memory, above " + limit_text(limit));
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
    a.consistency = check_recording_consistency(c.fine, a.fine);
    return a;
  }
  a.ok = true;
  a.consistency = judge_consistency(c.fine, a.fine, a.ok, a.failure);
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
  if (a.consistency.checked) j["consistency"] = a.consistency.to_json();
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
