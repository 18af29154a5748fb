#include "design.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "coarse.hpp"  // AlignmentError
#include "covariance_analysis.hpp"
#include "io/format.hpp"
#include "io/publish.hpp"  // throw_if_interrupted
#include "montecarlo.hpp"
#include "observability.hpp"  // describe_schedule
#include "report.hpp"
#include "units.hpp"

namespace platalign {

using nlohmann::json;

namespace {

constexpr double kNever = std::numeric_limits<double>::infinity();

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

struct Candidate {
  json schedule;  ///< a /schedule/fine
  std::string label;
  bool ok = false;
  std::string failure;
  double score_s = kNever;          ///< the largest time-to-bound over the fine claims
  double margin = -kNever;          ///< the smallest margin / bound at the claims' times
  int attitudes = 0;                ///< nominal trajectories of the analysis
  std::vector<ClaimResult> claims;  ///< the fine claims
  CovarianceEnvelopes fine;         ///< kept for the winner and the case's own schedule
};

bool better(const Candidate& a, const Candidate& b) {
  if (a.ok != b.ok) return a.ok;
  if (a.score_s != b.score_s) return a.score_s < b.score_s;
  return a.margin > b.margin;
}

std::string axis_name(int k) { return std::string(1, "xyz"[k]); }

/// The family, in a fixed order.
std::vector<Candidate> family(const DesignOptions& o) {
  std::vector<double> rates;
  for (double r : o.rates_deg_per_s)
    if (r > 0 && r < o.max_rate_deg_per_s) rates.push_back(r);
  rates.push_back(o.max_rate_deg_per_s);
  std::sort(rates.begin(), rates.end());
  rates.erase(std::unique(rates.begin(), rates.end()), rates.end());
  std::vector<Candidate> out;
  for (int k = 0; k < 3; ++k)
    for (double r : rates) {
      Candidate c;
      c.schedule = {{"preset", "single_axis"}, {"axis", axis_name(k)}, {"rate_deg_per_s", r}};
      c.label = "single-axis " + axis_name(k) + " at " + format_number(r, 4) + " deg/s";
      out.push_back(std::move(c));
    }
  std::vector<std::vector<int>> sequences;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      if (b == a) continue;
      sequences.push_back({a, b});
      for (int c = 0; c < 3; ++c)
        if (c != a && c != b) sequences.push_back({a, b, c});
    }
  for (const auto& seq : sequences)
    for (double r : rates)
      for (double d : o.dwells_s) {
        Candidate c;
        json axes = json::array();
        std::string s;
        for (int k : seq) {
          axes.push_back(axis_name(k));
          s += axis_name(k);
        }
        c.schedule = {
            {"preset", "multi_axis"}, {"axes", axes}, {"rate_deg_per_s", r}, {"segment_s", d}};
        c.label = "multi-axis " + s + " at " + format_number(r, 4) + " deg/s, " +
                  format_number(d, 4) + " s per axis";
        out.push_back(std::move(c));
      }
  return out;
}

Case candidate_case(const json& base_doc, const json& schedule, const std::string& origin) {
  json doc = base_doc;
  doc["schedule"]["fine"] = schedule;
  return parse_case(doc, origin);
}

/// The covariance analysis of one candidate on `attitudes` nominal trajectories.
void evaluate(const json& base_doc, const DesignOptions& o, int attitudes, Candidate& cand) {
  cand.attitudes = attitudes;
  cand.claims.clear();
  try {
    const Case c = candidate_case(base_doc, cand.schedule, o.case_file + " (" + cand.label + ")");
    CovarianceOptions co;
    co.attitude_samples = attitudes;
    co.threads = o.threads;
    const CovarianceResult r = covariance_analysis(c, co);
    cand.score_s = 0.0;
    cand.margin = kNever;
    for (const ClaimResult& cr : covariance_claims(c, r)) {
      if (cr.claim.phase != "fine") continue;
      cand.score_s = std::max(cand.score_s, cr.time_to_bound_s ? *cr.time_to_bound_s : kNever);
      cand.margin = std::min(cand.margin, cr.margin_rad / cr.claim.bound_rad);
      cand.claims.push_back(cr);
    }
    cand.fine = covariance_envelopes(r.fine);
    cand.ok = true;
  } catch (const AlignmentError& e) {
    cand.ok = false;
    cand.failure = e.what();
  } catch (const std::runtime_error& e) {  // the filter fails on a nominal run
    if (dynamic_cast<const Interrupted*>(&e)) throw;
    cand.ok = false;
    cand.failure = e.what();
  }
}

json claims_json(const std::vector<ClaimResult>& claims) {
  json a = json::array();
  for (const ClaimResult& v : claims)
    a.push_back(
        {{"id", v.claim.id},
         {"quantity", v.claim.quantity},
         {"bound_arcsec", v.claim.bound_rad / units::arcsec},
         {"by_time_s", v.claim.by_time_s},
         {"three_sigma_arcsec", num(v.three_sigma_rad / units::arcsec)},
         {"margin_arcsec", num(v.margin_rad / units::arcsec)},
         {"time_to_bound_s", v.time_to_bound_s ? json(*v.time_to_bound_s) : json(nullptr)}});
  return a;
}

json candidate_json(const Candidate& c) {
  return {{"label", c.label},
          {"schedule", c.schedule},
          {"ok", c.ok},
          {"failure", c.failure},
          {"attitudes", c.attitudes},
          {"time_to_bound_s", num(c.score_s)},
          {"min_relative_margin", num(c.margin)},
          {"claims", claims_json(c.claims)}};
}

/// Level (max of alpha, gamma) and azimuth 3 sigma of a covariance envelope, arcsec.
json envelope_json(const CovarianceEnvelopes& e) {
  json t = json::array(), level = json::array(), az = json::array();
  for (std::size_t j = 0; j < e.beta.t_s.size(); ++j) {
    t.push_back(e.beta.t_s[j]);
    level.push_back(
        num(std::max(e.alpha.stats[j].three_sigma, e.gamma.stats[j].three_sigma) / units::arcsec));
    az.push_back(num(e.beta.stats[j].three_sigma / units::arcsec));
  }
  return {{"t_s", t}, {"level_three_sigma_arcsec", level}, {"azimuth_three_sigma_arcsec", az}};
}

/// The Monte Carlo of a schedule: its verdicts, failed runs, fine NEES state.
json confirm(const json& base_doc, const json& schedule, const std::string& label,
             const DesignOptions& o) {
  const Case c = candidate_case(base_doc, schedule, o.case_file + " (" + label + ")");
  McOptions mo;
  mo.runs = o.confirm_runs;
  mo.seed = o.seed;
  mo.threads = o.threads;
  mo.keep_per_run = false;
  const McData d = run_monte_carlo(c, mo);
  ReportContext ctx;
  ctx.case_file = o.case_file;
  ctx.covariance_analysis = false;
  const json rep = build_report(c, d, mo, ctx);
  json verdicts = json::array();
  for (const json& v : rep.at("verdicts"))
    verdicts.push_back({{"id", v.at("id")},
                        {"phase", v.at("phase")},
                        {"quantity", v.at("quantity")},
                        {"bound_arcsec", v.at("bound_arcsec")},
                        {"by_time_s", v.at("by_time_s")},
                        {"three_sigma_arcsec", v.at("three_sigma_arcsec")},
                        {"three_sigma_ci95_arcsec", v.at("three_sigma_ci95_arcsec")},
                        {"margin_arcsec", v.at("margin_arcsec")},
                        {"verdict", v.at("verdict")},
                        {"reason", v.at("reason")},
                        {"time_to_bound_s", v.at("time_to_bound_s")}});
  return {{"label", label},
          {"runs", rep.at("runs")},
          {"seed", o.seed},
          {"verdicts", verdicts},
          {"wall_s", rep.at("performance").at("wall_s")}};
}

}  // namespace

json design_schedule(const json& base_doc, const DesignOptions& o) {
  if (!(o.max_rate_deg_per_s > 0.0 && o.max_rate_deg_per_s <= kDesignMaxRateLimit_deg_per_s))
    throw std::invalid_argument("--max-rate-deg-per-s: out of (0, 1000]");
  const Case base = parse_case(base_doc, o.case_file);
  if (std::none_of(base.claims.begin(), base.claims.end(),
                   [](const Claim& c) { return c.phase == "fine"; }))
    throw CaseError(o.case_file +
                    ": /claims: the case states no fine claim to design for (add "
                    "/requirements or /claims)");
  if (base.accelerometer.sample != SampleKind::kInstantaneous)
    throw CaseError(o.case_file +
                    ": /accelerometer/sample: \"period_mean\" is not supported by the "
                    "covariance analysis the design ranks with (docs/algorithm.md §9)");
  if (!base.fine.augment.empty())
    throw CaseError(o.case_file +
                    ": /fine/augment: the covariance analysis the design ranks with replays the "
                    "9-state filter only (docs/algorithm.md §11)");
  std::vector<Candidate> cands = family(o);
  const int n = static_cast<int>(cands.size());
  for (int i = 0; i < n; ++i) {
    throw_if_interrupted();
    evaluate(base_doc, o, o.screen_attitudes, cands[i]);
    if (o.progress) o.progress("screen", i + 1, n);
  }
  std::stable_sort(cands.begin(), cands.end(), better);
  const int finalists = std::min(o.finalists, n);
  for (int i = 0; i < finalists; ++i) {
    throw_if_interrupted();
    evaluate(base_doc, o, o.final_attitudes, cands[i]);
    if (o.progress) o.progress("final", i + 1, finalists);
  }
  std::stable_sort(cands.begin(), cands.begin() + finalists, better);
  Candidate own;
  own.schedule = base_doc.contains("schedule") && base_doc["schedule"].contains("fine")
                     ? base_doc["schedule"]["fine"]
                     : base.echo["schedule"]["fine"];
  own.label = "the case's own schedule: " + describe_schedule(base.fine_schedule);
  evaluate(base_doc, o, o.final_attitudes, own);

  json doc;
  doc["schema"] = kDesignSchema;
  doc["tool"] = tool_json();
  doc["generated_utc"] = utc_now();
  doc["case"] = {{"name", base.name}, {"file", o.case_file}, {"description", base.description}};
  doc["family"] = {{"max_rate_deg_per_s", o.max_rate_deg_per_s},
                   {"rates_deg_per_s", o.rates_deg_per_s},
                   {"dwells_s", o.dwells_s},
                   {"axes",
                    "platform x, y, z; single-axis, and every ordered sequence of 2 or 3 "
                    "distinct axes for multi-axis"},
                   {"candidates", n},
                   {"screen_attitudes", o.screen_attitudes},
                   {"final_attitudes", o.final_attitudes},
                   {"finalists", finalists}};
  doc["ranking"] =
      "the largest time-to-bound over the fine claims (first epoch after which the linear "
      "covariance analysis' 3 sigma of the true error stays below the bound); never reached "
      "ranks last; ties by the smallest margin / bound, larger first";
  json fine_claims = json::array();
  for (const Claim& c : base.claims)
    if (c.phase == "fine")
      fine_claims.push_back({{"id", c.id},
                             {"quantity", c.quantity},
                             {"bound_arcsec", c.bound_rad / units::arcsec},
                             {"by_time_s", c.by_time_s}});
  doc["fine_claims"] = fine_claims;
  json finals = json::array(), screened = json::array();
  for (int i = 0; i < n; ++i)
    (i < finalists ? finals : screened).push_back(candidate_json(cands[i]));
  const Candidate& best = cands.front();
  doc["best"] = candidate_json(best);
  doc["best"]["envelope"] = envelope_json(best.fine);
  doc["own"] = candidate_json(own);
  doc["own"]["envelope"] = own.ok ? envelope_json(own.fine) : json(nullptr);
  json ups = json::array();
  for (int i = 1; i <= o.runner_ups && i < finalists; ++i) ups.push_back(candidate_json(cands[i]));
  doc["runner_ups"] = ups;
  doc["finalists"] = finals;
  doc["screened"] = screened;
  int failed = 0;
  for (const Candidate& c : cands) failed += c.ok ? 0 : 1;
  doc["failed_candidates"] = failed;
  if (o.progress) o.progress("confirm", 0, 2);
  json confirmation = json::object();
  if (best.ok) confirmation["best"] = confirm(base_doc, best.schedule, best.label, o);
  if (o.progress) o.progress("confirm", 1, 2);
  if (own.ok) confirmation["own"] = confirm(base_doc, own.schedule, own.label, o);
  if (o.progress) o.progress("confirm", 2, 2);
  doc["confirmation"] = confirmation;
  return doc;
}

json designed_case(const json& base_doc, const json& design) {
  json doc = base_doc;
  const json& best = design.at("best");
  doc["schedule"]["fine"] = best.at("schedule");
  doc["name"] = base_doc.value("name", std::string("case")) + "_designed";
  const bool met = !best.at("time_to_bound_s").is_null();
  const std::string family =
      std::to_string(design.at("family").at("candidates").get<int>()) + " candidates within " +
      format_number(design.at("family").at("max_rate_deg_per_s").get<double>(), 4) + " deg/s";
  doc["description"] =
      "The fine schedule of " + design.at("case").at("file").get<std::string>() +
      " designed by `platalign design` (" + best.at("label").get<std::string>() +
      (met ? ", the fastest of " + family + " to the fine claims at 3 sigma"
           : ": none of " + family +
                 " meets the fine claims at 3 sigma; this is the closest, "
                 "smallest margin / bound " +
                 (best.at("min_relative_margin").is_number()
                      ? format_number(best.at("min_relative_margin").get<double>(), 3)
                      : std::string("n/a (every candidate failed)"))) +
      ", by the linear covariance analysis); otherwise the case as it was: " +
      base_doc.value("description", std::string());
  if (doc.contains("assumptions") && doc["assumptions"].is_array())
    for (json& a : doc["assumptions"]) {
      const std::string p = a.value("parameter", std::string());
      if (p.find("torque schedule") != std::string::npos && p.find("fine") != std::string::npos) {
        a["value"] = best.at("label");
        a["reason"] = met ? "Designed by `platalign design`: the fastest schedule of its family "
                            "to the fine claims at 3 sigma (design.json, with its Monte Carlo "
                            "confirmation)."
                          : "Designed by `platalign design`: no schedule of its family meets the "
                            "fine claims at 3 sigma; the closest (design.json).";
      }
    }
  return doc;
}

}  // namespace platalign
