#pragma once
/// \file recording.hpp
/// Recorded alignment data (docs/recording.md): what a platform computer logs during an
/// alignment on a static base, and nothing of the truth. Row k (k = 1 ... K) is the sample
/// at t_k = k T: the rate commanded over (t_{k-1}, t_k] (platform axes) and the
/// accelerometer output at t_k (the input half of the trace, docs/algorithm.md §7).
///
/// Two forms, told apart by the file's content:
///  * CSV: a header line naming the columns with their units, then one row per sample:
///      t_s, w_cmd_x_<u>, w_cmd_y_<u>, w_cmd_z_<u>, f_x_<v>, f_y_<v>, f_z_<v>
///    with <u> rad_per_s or deg_per_s and <v> mps2 or g (9.80665 m/s^2); converted to SI
///    here, at the edge;
///  * JSON: {"format": "platalign-recording/1", "samples": {"t_s": [K],
///    "w_cmd_rad_per_s": [K x 3], "f_p_mps2": [K x 3]}}; an exported trace
///    ("platalign-trace/1") is read through the same "samples" block.
/// The site, the timing (T, the filter period, the coarse window), the coarse solver and
/// the filter tuning come from a case file, as for a simulated run.
///
/// Bad input (exit 2; the message names the file, the line or JSON pointer and the field):
/// a missing or unknown column, a unit other than those above, a non-number, a timestamp
/// that is not k T (a gap, a duplicate, a step backwards), a rate beyond 1000 deg/s, a
/// specific force whose magnitude is not the site's gravity within 5 % (a static base:
/// wrong units or a broken axis), fewer samples than the coarse window and one filter period.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "coarse.hpp"
#include "fine.hpp"

namespace platalign {

inline constexpr const char* kRecordingFormat = "platalign-recording/1";
inline constexpr const char* kAlignRunSchema = "platalign-align-run/1";
/// Stated ranges of a recording's values.
inline constexpr double kRecordingMaxRate_deg_per_s = 1000.0;
inline constexpr double kRecordingGravityTolerance = 0.05;  ///< | |f| / g - 1 | at most
/// A timestamp is k T within this fraction of T.
inline constexpr double kRecordingTimeTolerance = 1e-6;

struct Recording {
  std::string file;
  std::string form;           ///< "csv", "recording" or "trace"
  std::uint64_t fnv1a64 = 0;  ///< of the file's bytes
  std::vector<double> t_s;    ///< [k-1]: t_k, s
  std::vector<Vec3> w_cmd_p;  ///< [k-1]: rad/s
  std::vector<Vec3> f_p;      ///< [k-1]: m/s^2
  std::vector<int> line;      ///< CSV: [k-1]: the file line of sample k (for messages)
};

/// Read a recording; its timestamps are checked against the torque period T and its
/// values against the site's gravity g. Throws InputError.
Recording load_recording(const std::string& file, double torque_period_s, double g_mps2);

/// The alignment of a recording with the case's settings: coarse over the case's window,
/// fine over every complete filter period after it (trailing samples of an incomplete
/// period are not used and are counted).
struct AlignedRecording {
  Measurements meas;
  CoarseResult coarse;
  FineResult fine;
  bool ok = false;
  std::string failure;  ///< degenerate coarse geometry, diverged filter
  int unused_samples = 0;
};
/// Throws InputError (naming the recording) for too few samples.
AlignedRecording align_recording(const Case& c, const Recording& r);

/// (roll, pitch, azimuth) of C_p_n = R_U(azimuth) R_E(pitch) R_N(roll), rad: the angles of
/// /initial_attitude (docs/conventions.md).
Vec3 attitude_angles(const Mat3& C_p_n);

/// run.json of `platalign align` (docs/recording.md): the case echo, the recording (file,
/// form, checksum, samples), the coarse solution and every fine epoch's attitude (C_p_n
/// and its angles), estimates and filter sigmas, full precision. No truth, no errors.
nlohmann::json build_align_run_json(const Case& c, const std::string& case_file, const Recording& r,
                                    const AlignedRecording& a);
/// history.csv of `platalign align`: one row per coarse history epoch and filter epoch:
/// phase_id, t_s, roll/pitch/azimuth (deg), the state estimates, the filter sigmas.
std::string build_align_history_csv(const AlignedRecording& a);

}  // namespace platalign
