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
#include "recording_consistency.hpp"

namespace platalign {

inline constexpr const char* kRecordingFormat = "platalign-recording/1";
inline constexpr const char* kAlignRunSchema = "platalign-align-run/1";
/// Stated ranges of a recording's values.
inline constexpr double kRecordingMaxRate_deg_per_s = 1000.0;
inline constexpr double kRecordingGravityTolerance = 0.05;  ///< | |f| / g - 1 | at most
/// A timestamp is k T within max(kRecordingTimeTolerance_s, kRecordingTimeToleranceFraction T)
/// (docs/recording.md): 5 us covers a logger's microsecond rounding (0.5 us) and a few us
/// of scheduling jitter at 100-1000 Hz; 1e-3 T lets a slower logger's jitter scale with its
/// period. Both are far below T / 2, so a lost sample (every later timestamp one T late), a
/// duplicate or a step back is still refused; and the sample-time error they admit turns a
/// platform rotating at 10 deg/s by at most 1e-3 T x 10 deg/s (0.36" at T = 0.01 s), which the
/// filter does not model.
inline constexpr double kRecordingTimeTolerance_s = 5e-6;
inline constexpr double kRecordingTimeToleranceFraction = 1e-3;
inline double recording_time_tolerance_s(double torque_period_s) {
  return kRecordingTimeTolerance_s > kRecordingTimeToleranceFraction * torque_period_s
             ? kRecordingTimeTolerance_s
             : kRecordingTimeToleranceFraction * torque_period_s;
}

/// Memory guards (docs/recording.md): a CSV row is at most this long (a file of NUL bytes
/// or a binary file is refused at its first 4 KiB, not read);
inline constexpr std::size_t kRecordingMaxLineBytes = 4096;
/// a sample in memory (Recording and Measurements, 108 bytes, with the vectors' growth);
inline constexpr double kRecordingBytesPerSample = 108.0;
inline constexpr double kAlignBytesPerSample = 2 * kRecordingBytesPerSample;
/// a filter epoch (FineEpoch, its run.json object and text, its history.csv row), per state
/// of the filter, and 8 n (n + 1) for the augmented filter's x_aug and P_full. Against the
/// peak RSS measured: paper_baseline over 30000 s (3e5 samples) 8.8 KB per epoch measured,
/// 10.6 KB estimated; full_error_model_augmented (48 states) over 2000 s 36.7 KB measured,
/// 39.3 KB estimated;
inline constexpr double kAlignBytesPerEpoch = 6144.0;
inline constexpr double kAlignBytesPerEpochState = 256.0;
/// a byte of JSON text parsed (the document: 16 bytes per value, twice for the arrays'
/// growth, for "0," of two bytes).
inline constexpr double kRecordingJsonBytesPerByte = 24.0;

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
  std::string failure;  ///< degenerate coarse geometry, diverged filter, inconsistent filter
  int unused_samples = 0;
  /// The filter's consistency with the recording (recording_consistency.hpp): a filter
  /// inconsistent with the data is not ok (its alignment is not a valid one).
  RecordingConsistency consistency;
};
/// Throws InputError (naming the recording) for too few samples, and for more than the
/// memory limit can hold (align_memory_bytes against monte_carlo_memory_limit()).
AlignedRecording align_recording(const Case& c, const Recording& r);
/// The estimated peak memory of aligning `samples` samples with the case (and writing
/// run.json and history.csv).
std::uint64_t align_memory_bytes(const Case& c, std::size_t samples);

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
