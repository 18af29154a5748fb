#include "sweep.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <deque>
#include <mutex>
#include <system_error>
#include <thread>

#include "io/publish.hpp"
#include "io/study_schema.hpp"
#include "montecarlo.hpp"
#include "report.hpp"
#include "version.hpp"

namespace platalign {

using nlohmann::json;

namespace {

const char* const kAngles[3] = {"alpha", "beta", "gamma"};

/// A point's result: its method and summary beside /status ok; a failed point's reason.
void add_summary(json& r, const SweepMethod& method, const json& summary) {
  r["method"] = method.id;
  for (auto it = summary.begin(); it != summary.end(); ++it) r[it.key()] = it.value();
}
json failed_point(const std::string& reason) { return {{"status", "failed"}, {"reason", reason}}; }
constexpr std::size_t kFailedRunsKept = 5;

/// `src` at `ptr`, or null when the report has none.
json at_or_null(const json& src, const std::string& ptr) {
  const json::json_pointer p(ptr);
  return src.contains(p) ? src.at(p) : json();
}

json summary_of(const json& s) {
  return {{"mean", at_or_null(s, "/mean")},
          {"std", at_or_null(s, "/std")},
          {"three_sigma", at_or_null(s, "/three_sigma")},
          {"three_sigma_ci95", at_or_null(s, "/three_sigma_ci95")}};
}

}  // namespace

json point_summary(const json& report) {
  json out;
  out["runs"] = {{"requested", at_or_null(report, "/runs/requested")},
                 {"succeeded", at_or_null(report, "/runs/succeeded")},
                 {"failed", at_or_null(report, "/runs/failed")},
                 {"failed_fraction", at_or_null(report, "/runs/failed_fraction")}};
  json failed = json::array();
  if (report.contains("failed_runs"))
    for (const json& f : report.at("failed_runs")) {
      if (failed.size() == kFailedRunsKept) break;
      failed.push_back(f);
    }
  out["failed_runs"] = failed;
  for (const char* phase : {"coarse", "fine"}) {
    const std::string p = std::string("/phases/") + phase;
    json ph = {{"t_s", at_or_null(report, p + "/t_s")}};
    for (const char* a : kAngles) {
      const std::string k = std::string(a) + "_arcsec";
      ph[k] = summary_of(at_or_null(report, p + "/" + k));
    }
    if (std::string(phase) == "fine") ph["nees"] = at_or_null(report, p + "/nees");
    out["phases"][phase] = ph;
  }
  json verdicts = json::array();
  if (report.contains("verdicts"))
    for (const json& v : report.at("verdicts")) {
      json w;
      for (const char* k :
           {"id", "phase", "quantity", "bound_arcsec", "by_time_s", "evaluated_at_s",
            "decisive_component", "three_sigma_arcsec", "three_sigma_ci95_arcsec", "margin_arcsec",
            "time_to_bound_s", "statistical_verdict", "verdict", "reason"})
        w[k] = v.contains(k) ? v.at(k) : json();
      w["consistency"] = v.contains("consistency") ? v.at("consistency") : json();
      verdicts.push_back(w);
    }
  out["verdicts"] = verdicts;
  json env = {{"t_s", at_or_null(report, "/envelopes/fine/t_s")}};
  for (const char* a : kAngles) {
    const std::string k = std::string(a) + "_arcsec";
    env[k] = at_or_null(report, "/envelopes/fine/" + k + "/three_sigma");
  }
  out["envelope_fine"] = env;
  return out;
}

SweepMethod monte_carlo_method() {
  SweepMethod m;
  m.id = "monte_carlo";
  m.title = "Monte Carlo (every point a full Monte Carlo with the study's runs and seed)";
  m.evaluate = [](const Case& c, const PointRequest& req) {
    // The statistics stream: a point's memory does not grow with its runs (without the
    // per-run output, which a sweep does not keep).
    check_monte_carlo_memory(c, static_cast<std::uint64_t>(req.runs), false,
                             req.origin + ": /runs");
    McOptions opt;
    opt.keep_per_run = false;
    opt.runs = req.runs;
    opt.seed = req.seed;
    opt.threads = req.threads;
    ReportContext ctx;
    ctx.case_file = req.origin;
    ctx.covariance_analysis = false;  // point_summary reads the Monte Carlo's statistics
    return monte_carlo_point_summary(c, run_monte_carlo(c, opt), opt, req.origin);
  };
  return m;
}

McOptions sweep_point_options(const Study& s, int threads) {
  McOptions opt;
  opt.keep_per_run = false;
  opt.runs = s.runs;
  opt.seed = s.seed;
  opt.threads = threads;
  return opt;
}

json monte_carlo_point_summary(const Case& c, const McData& d, const McOptions& opt,
                               const std::string& origin) {
  ReportContext ctx;
  ctx.case_file = origin;
  ctx.covariance_analysis = false;  // point_summary reads the Monte Carlo's statistics
  return point_summary(build_report(c, d, opt, ctx));
}

SweepPlan plan_sweep(const Study& s) {
  SweepPlan plan;
  plan.points = study_points(s);
  plan.blocks_per_point = (s.runs + kStatsBlockRuns - 1) / kStatsBlockRuns;
  plan.cases.resize(plan.points.size());
  plan.reasons.resize(plan.points.size());
  for (std::size_t i = 0; i < plan.points.size(); ++i) {
    const StudyPoint& p = plan.points[i];
    // What evaluate_point() and monte_carlo_method() refuse before any run, in their words.
    try {
      if (!p.error.empty()) throw InputError(p.origin + ": " + p.error);
      Case c = parse_case(p.case_doc, p.origin);
      check_monte_carlo_memory(c, static_cast<std::uint64_t>(s.runs), false, p.origin + ": /runs");
      plan.cases[i] = std::move(c);
      plan.valid.push_back(static_cast<int>(i));
    } catch (const Interrupted&) {
      throw;
    } catch (const std::exception& e) {
      plan.reasons[i] = e.what();
    }
  }
  return plan;
}

SweepItem SweepPlan::item(std::int64_t i) const {
  return {valid[static_cast<std::size_t>(i / blocks_per_point)],
          static_cast<int>(i % blocks_per_point)};
}

std::vector<std::optional<McPart>> run_sweep_items(
    const Study& s, const SweepPlan& plan, int threads,
    const std::function<std::int64_t(int worker)>& next_item) {
  std::vector<std::optional<McPart>> parts(plan.points.size());
  const McOptions opt = sweep_point_options(s, threads);
  const std::int64_t items = plan.items();
  // Items come in order (a counter or a range): a worker that draws one of a later point
  // than the one in progress leaves it in `ahead` for that point's turn, and the point's
  // part ends (next_block is called by one worker at a time).
  std::deque<std::int64_t> ahead;
  const auto peek = [&](int worker) -> std::int64_t {
    if (ahead.empty()) {
      const std::int64_t i = next_item(worker);
      if (i < 0 || i >= items) return -1;
      ahead.push_back(i);
    }
    return ahead.front();
  };
  for (std::int64_t first = peek(0); first >= 0; first = peek(0)) {
    const int point = plan.item(first).point;
    McPart part = run_monte_carlo_part(*plan.cases[static_cast<std::size_t>(point)], opt,
                                       [&](int worker) -> int {
                                         const std::int64_t i = peek(worker);
                                         if (i < 0 || plan.item(i).point != point) return -1;
                                         ahead.pop_front();
                                         return plan.item(i).block;
                                       });
    if (parts[static_cast<std::size_t>(point)])
      throw std::logic_error("run_sweep_items: point " + std::to_string(point) + " twice");
    parts[static_cast<std::size_t>(point)].emplace(std::move(part));
  }
  return parts;
}

json finish_sweep_point(const Study& s, const SweepMethod& method, const SweepPlan& plan, int point,
                        McPart&& part, double* wall_s) {
  const auto i = static_cast<std::size_t>(point);
  json r;
  r["status"] = "ok";
  try {
    const Case& c = *plan.cases[i];
    const McOptions opt = sweep_point_options(s, 0);
    const McData d = finish_monte_carlo(c, opt, std::move(part));
    if (wall_s) *wall_s = d.wall_s;
    add_summary(r, method, monte_carlo_point_summary(c, d, opt, plan.points[i].origin));
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& e) {
    r = failed_point(e.what());
  }
  return r;
}

SweepResult finish_sweep(const Study& s, const SweepMethod& method, const SweepPlan& plan,
                         std::vector<json>&& results, const std::vector<double>& wall,
                         const SweepLayout& layout) {
  for (std::size_t i = 0; i < plan.points.size(); ++i)
    if (!plan.cases[i]) results[i] = failed_point(plan.reasons[i]);
  return assemble_sweep(s, method, plan.points, std::move(results), wall, layout);
}

SweepResult run_sweep(const Study& s, const SweepMethod& method, const SweepOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<StudyPoint> points = study_points(s);
  const int n = static_cast<int>(points.size());
  const int hw = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int threads = opt.threads > 0 ? opt.threads : hw;
  SweepResult res;
  res.points = n;
  // At most one point per thread and per point: --threads bounds the threads in all.
  res.jobs = std::clamp(opt.jobs > 0 ? opt.jobs : threads, 1, std::max(1, std::min(n, threads)));
  res.threads_per_point = std::max(1, threads / res.jobs);

  std::vector<json> results(points.size());
  std::vector<double> wall(points.size(), 0.0);
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::mutex mu;
  int done = 0;
  int interrupted_by = 0;

  const auto evaluate_point = [&](const StudyPoint& p) {
    json r;
    r["status"] = "ok";
    try {
      if (!p.error.empty()) throw InputError(p.origin + ": " + p.error);
      const Case c = parse_case(p.case_doc, p.origin);
      PointRequest req;
      req.runs = s.runs;
      req.seed = s.seed;
      req.threads = res.threads_per_point;
      req.concurrent = res.jobs;
      req.origin = p.origin;
      add_summary(r, method, method.evaluate(c, req));
    } catch (const Interrupted&) {
      throw;
    } catch (const std::exception& e) {
      r = failed_point(e.what());
    }
    return r;
  };

  const auto worker = [&] {
    for (;;) {
      if (stop.load()) return;
      const int i = next.fetch_add(1);
      if (i >= n) return;
      const auto p0 = std::chrono::steady_clock::now();
      json r;
      try {
        throw_if_interrupted();
        r = evaluate_point(points[static_cast<std::size_t>(i)]);
      } catch (const Interrupted& e) {
        const std::lock_guard<std::mutex> lock(mu);
        interrupted_by = e.signal();
        stop = true;
        return;
      }
      wall[static_cast<std::size_t>(i)] =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - p0).count();
      const bool failed = r.at("status") == "failed";
      results[static_cast<std::size_t>(i)] = std::move(r);
      const std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (opt.progress) opt.progress(done, n, i, failed);
    }
  };

  std::vector<std::thread> pool;
  std::string thread_error;
  for (int j = 0; j < res.jobs; ++j) {
    try {
      pool.emplace_back(worker);
    } catch (const std::system_error& e) {
      stop = true;
      thread_error = e.what();
      break;
    }
  }
  for (auto& t : pool) t.join();
  if (interrupted_by) throw Interrupted(interrupted_by);
  throw_if_interrupted();
  if (!thread_error.empty())
    throw std::runtime_error("cannot create a sweep worker thread: " + thread_error);
  SweepLayout layout;
  layout.jobs = res.jobs;
  layout.threads_per_point = res.threads_per_point;
  layout.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return assemble_sweep(s, method, points, std::move(results), wall, layout);
}

SweepResult assemble_sweep(const Study& s, const SweepMethod& method,
                           const std::vector<StudyPoint>& points, std::vector<json> results,
                           const std::vector<double>& wall, const SweepLayout& layout) {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(points.size());
  SweepResult res;
  res.points = n;
  res.jobs = layout.jobs;
  res.threads_per_point = layout.threads_per_point;
  json doc;
  doc["schema"] = kStudyReportSchema;
  doc["tool"] = tool_json();
  doc["generated_utc"] = utc_now();
  doc["study"] = {{"name", s.name},
                  {"description", s.description},
                  {"file", s.file},
                  {"base_case", s.base_case},
                  {"base_case_name", s.base_case_name},
                  {"overrides", s.overrides},
                  {"combine", s.combine},
                  {"runs", s.runs},
                  {"seed", s.seed},
                  {"method", method.id},
                  {"method_title", method.title},
                  {"echo", s.echo}};
  json axes = json::array();
  for (const StudyAxis& a : s.axes)
    axes.push_back({{"key", a.key},
                    {"label", a.label},
                    {"unit", a.unit},
                    {"spacing", to_string(a.spacing)},
                    {"numeric", a.numeric},
                    {"values", a.values},
                    {"value_labels", a.value_labels}});
  doc["axes"] = axes;
  json claims = json::array();
  json pts = json::array();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const StudyPoint& p = points[i];
    json point = {{"index", p.index}, {"value_index", p.value_index}};
    json values = json::array();
    for (std::size_t a = 0; a < s.axes.size(); ++a)
      values.push_back(s.axes[a].values[p.value_index[a]]);
    point["values"] = values;
    json& r = results[i];
    if (r.at("status") == "failed") ++res.failed;
    for (auto it = r.begin(); it != r.end(); ++it) point[it.key()] = it.value();
    if (r.contains("verdicts"))
      for (const json& v : r.at("verdicts")) {
        const bool known = std::any_of(claims.begin(), claims.end(),
                                       [&](const json& c) { return c.at("id") == v.at("id"); });
        if (!known)
          claims.push_back({{"id", v.at("id")},
                            {"phase", v.at("phase")},
                            {"quantity", v.at("quantity")},
                            {"bound_arcsec", v.at("bound_arcsec")},
                            {"by_time_s", v.at("by_time_s")}});
      }
    pts.push_back(std::move(point));
    r = json();  // the copy in the document is the one kept
  }
  doc["claims"] = claims;
  doc["points"] = pts;
  doc["summary"] = {{"points", n}, {"ok", n - res.failed}, {"failed", res.failed}};
  res.wall_s =
      layout.wall_s + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  doc["performance"] = {{"wall_s", res.wall_s},
                        {"jobs", res.jobs},
                        {"threads_per_point", res.threads_per_point},
                        {"mpi_ranks", layout.mpi_ranks},
                        {"shards", layout.shards},
                        {"point_wall_s", wall}};
  res.doc = std::move(doc);
  return res;
}

namespace {

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

double number_at(const json& j, const std::string& ptr) {
  const json::json_pointer p(ptr);
  if (!j.contains(p)) return NAN;
  const json& v = j.at(p);
  if (v.is_number()) return v.get<double>();
  if (v.is_boolean()) return v.get<bool>() ? 1.0 : 0.0;
  return NAN;
}

std::string column_stem(const std::string& key) {
  std::string out;
  for (const char ch : key.substr(1)) out += (ch == '/' || ch == '~') ? '_' : ch;
  return out;
}

}  // namespace

std::string build_study_csv(const json& doc) {
  std::vector<std::string> head = {"point"};
  const json& axes = doc.at("axes");
  for (std::size_t a = 0; a < axes.size(); ++a)
    head.push_back("axis" + std::to_string(a) + "_" + column_stem(axes[a].at("key")) +
                   (axes[a].at("numeric").get<bool>() ? "" : "_index"));
  head.push_back("ok");
  head.push_back("runs_failed");
  for (const char* phase : {"coarse", "fine"})
    for (const char* a : kAngles)
      for (const char* k : {"3sigma", "ci95_lo", "ci95_hi"})
        head.push_back(std::string(phase) + "_" + a + "_" + k + "_arcsec");
  head.push_back("fine_nees_mean");
  head.push_back("fine_nees_consistent");
  const json& claims = doc.at("claims");
  for (const json& c : claims) {
    const std::string id = c.at("id");
    for (const char* k :
         {"_3sigma_arcsec", "_margin_arcsec", "_time_to_bound_s", "_reached", "_verdict"})
      head.push_back(id + k);
  }
  std::string out;
  for (std::size_t i = 0; i < head.size(); ++i) out += (i ? "," : "") + head[i];
  out += "\n";
  for (const json& p : doc.at("points")) {
    std::vector<double> row = {p.at("index").get<double>()};
    for (std::size_t a = 0; a < axes.size(); ++a)
      row.push_back(axes[a].at("numeric").get<bool>() ? p.at("values")[a].get<double>()
                                                      : p.at("value_index")[a].get<double>());
    const bool ok = p.at("status") == "ok";
    row.push_back(ok ? 1.0 : 0.0);
    row.push_back(number_at(p, "/runs/failed"));
    for (const char* phase : {"coarse", "fine"})
      for (const char* a : kAngles) {
        const std::string s = std::string("/phases/") + phase + "/" + a + "_arcsec";
        row.push_back(number_at(p, s + "/three_sigma"));
        row.push_back(number_at(p, s + "/three_sigma_ci95/0"));
        row.push_back(number_at(p, s + "/three_sigma_ci95/1"));
      }
    row.push_back(number_at(p, "/phases/fine/nees/mean"));
    row.push_back(number_at(p, "/phases/fine/nees/consistent"));
    for (const json& c : claims) {
      const json* v = nullptr;
      if (p.contains("verdicts"))
        for (const json& w : p.at("verdicts"))
          if (w.at("id") == c.at("id")) v = &w;
      if (!v) {
        for (int k = 0; k < 5; ++k) row.push_back(NAN);
        continue;
      }
      row.push_back(number_at(*v, "/three_sigma_arcsec"));
      row.push_back(number_at(*v, "/margin_arcsec"));
      const double ttb = number_at(*v, "/time_to_bound_s");
      row.push_back(ttb);
      row.push_back(std::isfinite(ttb) ? 1.0 : 0.0);
      const std::string verdict =
          v->at("verdict").is_string() ? v->at("verdict").get<std::string>() : "";
      row.push_back(verdict == "pass"            ? 1.0
                    : verdict == "fail"          ? -1.0
                    : verdict == "indeterminate" ? 0.0
                                                 : NAN);
    }
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + csv_number(row[i]);
    out += "\n";
  }
  return out;
}

}  // namespace platalign
