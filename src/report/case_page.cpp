// The case page: one report.json as verdicts, tables and figures.
#include <algorithm>
#include <cctype>
#include <map>

#include "io/format.hpp"
#include "report/cells.hpp"
#include "report/layout.hpp"
#include "report/pages.hpp"

namespace platalign::report {

namespace {

/// A fraction at `ptr` printed as a percentage (data-scale 100).
Span percent_span(const JsonReader& d, const std::string& ptr) {
  Span s = num_span(d, ptr);
  s.scale = 100.0;
  s.text = format_number(100.0 * d.number_or_nan(ptr));
  return s;
}

/// Does the case compare itself with the paper ("reference": "paper")? Only then does the
/// page show the paper's numbers (an older report without /reference does not).
bool paper_reference(const JsonReader& d) {
  return d.has("/reference") && d.text("/reference") == "paper";
}

/// Did the verdict at v rest on a filter whose NEES is outside its band?
bool on_inconsistent_filter(const JsonReader& d, const std::string& v) {
  return d.has(v + "/consistency/consistent") && !d.boolean(v + "/consistency/consistent");
}

/// The failed runs, first: the statistics leave them out, the verdicts count them.
void failed_runs_headline(Page& page, const JsonReader& d) {
  if (d.integer("/runs/failed") == 0) {
    page.para({text_span("All "), int_span(d, "/runs/requested"), text_span(" runs succeeded.")},
              "summary");
    return;
  }
  Span warn{"\u26A0"};
  warn.hidden = true;
  warn.md_text = "\u26A0\uFE0F";
  Span count = int_span(d, "/runs/failed");
  count.cls = "badge v-fail";
  std::vector<Span> s{warn,
                      text_span(" "),
                      count,
                      text_span(" of "),
                      int_span(d, "/runs/requested"),
                      text_span(" runs failed")};
  if (d.has("/runs/failed_fraction")) {
    s.insert(s.end(), {text_span(" ("), percent_span(d, "/runs/failed_fraction"), text_span(" %")});
    if (d.has("/runs/failed_run_allowance"))
      s.insert(s.end(), {text_span("; allowed: "), percent_span(d, "/runs/failed_run_allowance"),
                         text_span(" %")});
    s.push_back(text_span(")"));
  }
  s.push_back(
      text_span(". The statistics below are over the successful runs only; a claim passes only "
                "when the failed runs are within the allowance (/monte_carlo/failed_run_allowance)."
                " Each failure is listed under Run."));
  page.para(s, "summary");
}

/// The reason of every verdict the failed runs or the filter's inconsistency bear on.
void failure_reasons(Page& page, const JsonReader& d) {
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
    const std::string v = json_child("/verdicts", i);
    const bool runs_failed = d.has(v + "/failed_runs") && d.integer(v + "/failed_runs") > 0;
    if (!d.has(v + "/reason") || !(runs_failed || on_inconsistent_filter(d, v))) continue;
    page.para(
        {text_span("Claim "), str_span(d, v + "/id"), text_span(": "), str_span(d, v + "/verdict"),
         text_span(" \u2014 "), str_span(d, v + "/reason"), text_span(".")},
        "summary");
  }
}

/// The filter consistency a fine verdict rests on: its NEES and band; "—" for a coarse one.
Cell consistency_cell(const JsonReader& d, const std::string& v) {
  if (!d.has(v + "/consistency") || d.at(v + "/consistency").is_null())
    return cell({text_span("\u2014")});
  const std::string c = v + "/consistency";
  const bool ok = d.boolean(c + "/consistent");
  return cell({num_span(d, c + "/nees_mean"), text_span(ok ? " in [" : " outside ["),
               num_span(d, c + "/nees_band95/0"), text_span(", "),
               num_span(d, c + "/nees_band95/1"), text_span("]")},
              ok ? "" : "v-fail");
}

/// "2 pass 1 fail 0 indeterminate" as badges.
std::vector<Span> verdict_count_badges(const JsonReader& d) {
  std::map<std::string, int> counts;
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i)
    ++counts[d.text(json_child("/verdicts", i) + "/verdict")];
  std::vector<Span> badges;
  for (const char* v : {"pass", "fail", "indeterminate"}) {
    Span s{std::to_string(counts[v]) + " " + v};
    s.cls = std::string("badge v-") + v;
    s.md_text =
        std::string(verdict_style(v).md_symbol) + " " + std::to_string(counts[v]) + " " + v + "  ";
    badges.push_back(s);
  }
  return badges;
}

/// The fine filter's consistency at the end of the run, in one line.
void consistency_headline(Page& page, const JsonReader& d) {
  const std::string n = "/phases/fine/nees";
  if (!d.has(n + "/consistent") || !d.at(n + "/consistent").is_boolean()) {
    page.para({text_span("Filter consistency: not evaluated (no NEES at the end of the run).")},
              "summary");
    return;
  }
  const bool ok = d.boolean(n + "/consistent");
  Span badge{ok ? "consistent" : "inconsistent"};
  badge.cls = std::string("badge ") + (ok ? "v-pass" : "v-fail");
  page.para({text_span("Filter: "), badge, text_span(" mean NEES "), num_span(d, n + "/mean"),
             text_span(ok ? " in its 95 % band [" : " outside its 95 % band ["),
             num_span(d, n + "/band95/0"), text_span(", "), num_span(d, n + "/band95/1"),
             text_span("] for "), int_span(d, n + "/dof"),
             text_span(" states at t = " + format_number(d.number_or_nan("/phases/fine/t_s")) +
                       " s" + (ok ? "." : ": the filter's σ does not describe its errors."))},
            "summary");
}

/// What a reviewer reads first: every verdict with its margin and time to bound, the
/// failed runs, the filter's consistency, and the headline figure.
void summary_section(Page& page, const JsonReader& d, const CaseFigures& figures) {
  page.heading("summary", "Summary");
  page.open("glance");
  page.open("glance-text");
  if (d.size("/verdicts") == 0) {
    page.para("No requirements given: nothing is judged.", "summary");
  } else {
    page.para(verdict_count_badges(d), "summary");
    Table t;
    t.head = {"claim", "verdict", "our 3σ / bound (″)", "margin (″)", "time to bound (s)"};
    for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
      const std::string v = json_child("/verdicts", i);
      Cell ttb = cell({time_to_bound_span(d, v), text_span(" (by "), num_span(d, v + "/by_time_s"),
                       text_span(")")});
      t.rows.push_back({cell({str_span(d, v + "/id")}), verdict_cell(d, v),
                        cell({num_span(d, v + "/three_sigma_arcsec"), text_span(" / "),
                              num_span(d, v + "/bound_arcsec")}),
                        cell({num_span(d, v + "/margin_arcsec")}), ttb});
    }
    page.table(std::move(t), "verdicts-summary");
  }
  failed_runs_headline(page, d);
  consistency_headline(page, d);
  if (d.has("/tuning/warnings") && d.size("/tuning/warnings") > 0)
    page.para({text_span("\u26A0 " + std::to_string(d.size("/tuning/warnings")) +
                         " filter tuning warning(s): listed under Verdicts.")},
              "summary");
  page.para(
      "Margin: bound − our 3σ (negative: over the bound). Time to bound: the first "
      "epoch after which 3σ stays below the bound. The figure shows both quantities over "
      "the whole alignment; details and the rule of each verdict follow.",
      "note");
  page.close();
  page.figures(figures.in(figure_block::kHeadline));
  page.close();
}

void verdict_section(Page& page, const JsonReader& d, ReportOutcome& outcome) {
  page.heading("verdicts", "Verdicts");
  if (d.size("/verdicts") == 0) {
    page.para(
        "No requirements given: the case states no bounds (/requirements), so nothing is "
        "judged. The results below are the case's own statistics.",
        "summary");
    return;
  }
  Table t;
  t.head = {"claim",
            "source",
            "phase, quantity",
            "bound (\u2033) by (s)",
            "evaluated at (s)",
            "decisive",
            "our 3\u03C3 [95 % interval] (\u2033)",
            "margin (\u2033)",
            "time to bound (s)",
            "filter NEES [95 % band]",
            "verdict"};
  std::map<std::string, int> counts;
  for (std::size_t i = 0; i < d.size("/verdicts"); ++i) {
    const std::string v = json_child("/verdicts", i);
    const std::string verdict = d.text(v + "/verdict");
    ++counts[verdict];
    const Cell ttb = cell({time_to_bound_span(d, v)});
    t.rows.push_back(
        {cell({str_span(d, v + "/id")}), cell({str_span(d, v + "/source")}, "source"),
         cell({str_span(d, v + "/phase"), text_span(" "), str_span(d, v + "/quantity")}),
         cell({num_span(d, v + "/bound_arcsec"), text_span(" by "), num_span(d, v + "/by_time_s")}),
         cell({num_span(d, v + "/evaluated_at_s")}), cell({str_span(d, v + "/decisive_component")}),
         cell({num_span(d, v + "/three_sigma_arcsec"), text_span(" ["),
               num_span(d, v + "/three_sigma_ci95_arcsec/0"), text_span(", "),
               num_span(d, v + "/three_sigma_ci95_arcsec/1"), text_span("]")}),
         cell({num_span(d, v + "/margin_arcsec")}), ttb, consistency_cell(d, v),
         verdict_cell(d, v)});
  }
  outcome.claims += static_cast<int>(d.size("/verdicts"));
  outcome.failed += counts["fail"];
  outcome.indeterminate += counts["indeterminate"];
  page.table(std::move(t), "verdicts");
  failure_reasons(page, d);
  page.para(
      "A claim passes when the whole 95 % interval of our 3\u03C3 lies below the bound, fails when "
      "it lies "
      "wholly above, and is indeterminate otherwise; it fails whatever its 3\u03C3 when more runs "
      "failed than the case allows (a failed run is an alignment that met no bound). Level = the "
      "larger of \u03B1 and \u03B3; azimuth = \u03B2. A fine verdict is indeterminate when the "
      "filter's mean NEES at its epoch lies outside its 95 % band (the filter's covariance does "
      "not describe its errors), unless the case accepts that "
      "(/requirements/accept_inconsistent_filter); coarse verdicts do not rest on the filter. "
      "Time to bound: the first epoch after which 3\u03C3 stays below the bound.",
      "note");
}

void table2_section(Page& page, const JsonReader& d) {
  page.heading("table2", "Table 2: paper vs ours");
  Table t;
  const std::string tc = format_number(d.number_or_nan("/phases/coarse/t_s"));
  const std::string tf = format_number(d.number_or_nan("/phases/fine/t_s"));
  t.head = {"angle",
            "coarse mean, paper (\u2033)",
            "coarse mean, ours (\u2033)",
            "coarse 3\u03C3, paper (\u2033)",
            "coarse 3\u03C3, ours [95 %] (\u2033)",
            "fine mean, paper (\u2033)",
            "fine mean, ours (\u2033)",
            "fine 3\u03C3, paper (\u2033)",
            "fine 3\u03C3, ours [95 %] (\u2033)"};
  for (const Angle& a : kAngles) {
    std::vector<Cell> row{cell(std::string(a.symbol) + " (" + a.about + ")")};
    for (const char* phase : {"coarse", "fine"}) {
      const std::string paper = std::string("/paper_table2/") + phase + "/" + a.key;
      const std::string ours = std::string("/phases/") + phase + "/" + a.key + "_arcsec";
      row.push_back(cell({num_span(d, paper + "/mean", 6)}));
      row.push_back(cell({num_span(d, ours + "/mean")}));
      row.push_back(cell({num_span(d, paper + "/three_sigma", 6)}));
      row.push_back(three_sigma_cell(d, ours));
    }
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t));
  std::vector<Span> note{
      text_span("Ours: coarse at t = " + tc + " s, fine at t = " + tf + " s, over "),
      int_span(d, "/runs/succeeded"), text_span(" successful runs. ")};
  if (d.has("/paper_table2/source")) note.push_back(str_span(d, "/paper_table2/source"));
  page.para(note, "note");
}

/// The case's own end-of-phase statistics, for a case that is not the paper's experiment:
/// no paper column beside them.
void results_section(Page& page, const JsonReader& d) {
  page.heading("results", "Results");
  Table t;
  t.head = {"angle", "coarse mean (\u2033)", "coarse 3\u03C3 [95 %] (\u2033)", "fine mean (\u2033)",
            "fine 3\u03C3 [95 %] (\u2033)"};
  for (const Angle& a : kAngles) {
    std::vector<Cell> row{cell(std::string(a.symbol) + " (" + a.about + ")")};
    for (const char* phase : {"coarse", "fine"}) {
      const std::string ours = std::string("/phases/") + phase + "/" + a.key + "_arcsec";
      row.push_back(cell({num_span(d, ours + "/mean")}));
      row.push_back(three_sigma_cell(d, ours));
    }
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t));
  page.para({text_span("Coarse at t = " + format_number(d.number_or_nan("/phases/coarse/t_s")) +
                       " s (the end of the coarse window), fine at t = " +
                       format_number(d.number_or_nan("/phases/fine/t_s")) +
                       " s (the end of the run), over "),
             int_span(d, "/runs/succeeded"),
             text_span(" successful runs. The case does not compare itself with the paper "
                       "(\"reference\": \"paper\" would add the paper's Table 2).")},
            "note");
}

void solver_section(Page& page, const JsonReader& d) {
  page.heading("solvers", "Coarse solver comparison");
  const std::string case_solver = d.text("/coarse_solver_comparison/case_solver");
  const std::vector<CoarseSolverRef> solvers = coarse_solvers(d);
  const bool paper = paper_reference(d);
  Table t;
  t.head = {"angle"};
  if (paper) t.head.push_back("paper Table 2 3\u03C3 (\u2033)");
  for (const CoarseSolverRef& s : solvers)
    t.head.push_back(s.title + (case_solver == s.id ? " (the case's)" : "") +
                     ": 3\u03C3 [95 %] (\u2033)");
  for (const Angle& a : kAngles) {
    std::vector<Cell> row{cell(std::string(a.symbol) + " (" + a.about + ")")};
    if (paper)
      row.push_back(
          cell({num_span(d, std::string("/paper_table2/coarse/") + a.key + "/three_sigma", 6)}));
    for (const CoarseSolverRef& s : solvers)
      row.push_back(
          three_sigma_cell(d, "/coarse_solver_comparison/" + s.id + "/" + a.key + "_arcsec"));
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t));
  std::vector<Span> note{text_span("Each solver on the same samples of every run, at t = ")};
  if (d.has("/coarse_solver_comparison/t_s"))
    note.push_back(num_span(d, "/coarse_solver_comparison/t_s"));
  else
    note.push_back(num_span(d, "/phases/coarse/t_s"));
  note.push_back(text_span(" s. The case uses "));
  note.push_back(str_span(d, "/coarse_solver_comparison/case_solver"));
  note.push_back(text_span("."));
  page.para(note, "note");
}

void predictions_section(Page& page, const JsonReader& d) {
  page.heading("predictions", "Analytic predictions vs measurements");
  const std::string case_solver = d.text("/coarse_solver_comparison/case_solver");
  // Beside the case's solver, every solver that uses all samples of the window: the
  // floors bind them, the two-epoch noise term does not.
  std::vector<CoarseSolverRef> all_sample;
  for (const CoarseSolverRef& s : coarse_solvers(d))
    if (!s.two_epoch) all_sample.push_back(s);
  Table t;
  t.head = {"quantity", "prediction (\u2033)",
            "measured 3\u03C3, case solver (" + case_solver + ") [95 %] (\u2033)"};
  for (const CoarseSolverRef& s : all_sample)
    t.head.push_back("measured 3\u03C3, " + s.id + " solver [95 %] (\u2033)");
  t.head.push_back("measured / predicted");
  struct Row {
    const char* label;
    const char* prediction;
    const char* angle;
  };
  for (const Row r : {Row{"coarse \u03B1 (level): 3\u03C3_\u2207 / g",
                          "coarse_level_three_sigma_bias_floor_arcsec", "alpha"},
                      Row{"coarse \u03B3 (level): 3\u03C3_\u2207 / g",
                          "coarse_level_three_sigma_bias_floor_arcsec", "gamma"},
                      Row{"coarse \u03B2 (azimuth): 3\u03C3_\u03B5 / (\u03A9_ie cos L)",
                          "coarse_azimuth_three_sigma_drift_floor_arcsec", "beta"},
                      Row{"coarse \u03B2, two-epoch solvers: drift \u2295 3\u221A2 \u03C3_a / (g "
                          "\u03A9_ie cos L \u0394t)",
                          "coarse_azimuth_three_sigma_two_epoch_arcsec", "beta"}}) {
    const std::string pred = std::string("/predictions/") + r.prediction;
    if (!d.has(pred)) continue;  // older reports
    const std::string measured = std::string("/phases/coarse/") + r.angle + "_arcsec";
    const double ratio = d.number_or_nan(measured + "/three_sigma") / d.number_or_nan(pred);
    std::vector<Cell> row{cell(r.label), cell({num_span(d, pred)}), three_sigma_cell(d, measured)};
    for (const CoarseSolverRef& s : all_sample)
      row.push_back(
          three_sigma_cell(d, "/coarse_solver_comparison/" + s.id + "/" + r.angle + "_arcsec"));
    row.push_back(cell(format_number(ratio, 3)));
    t.rows.push_back(std::move(row));
  }
  page.table(std::move(t));
  if (d.has("/predictions/explanation")) {
    page.open("", "Where the predictions come from");
    page.para({str_span(d, "/predictions/explanation")}, "note");
    page.close();
  }
}

/// The filter's own prediction of its error against the Monte Carlo scatter: the angles,
/// then every component of every estimated block of /state_layout.
void filter_honesty_table(Page& page, const JsonReader& d) {
  Table f;
  f.head = {"fine state error at t = " + format_number(d.number_or_nan("/phases/fine/t_s")) + " s",
            "unit", "filter 3\u03C3 (3 \u00D7 rms \u03C3)", "Monte Carlo 3\u03C3 [95 %]",
            "Monte Carlo / filter"};
  struct State {
    std::string label, summary, sigma, unit;
  };
  std::vector<State> states;
  for (const Angle& a : kAngles)
    states.push_back({std::string(a.symbol) + " (" + a.about + ")", std::string(a.key) + "_arcsec",
                      std::string("filter_sigma_") + a.key + "_arcsec_rms", "\u2033"});
  for (const StateBlock& b : estimated_blocks(state_layout(d)))
    for (const std::string& c : b.components)
      states.push_back({b.symbol + "," + c, b.summary_key(c), b.sigma_key(c, "rms"), b.unit_label});
  for (const State& s : states) {
    const std::string sigma = "/phases/fine/" + s.sigma;
    const std::string summary = "/phases/fine/" + s.summary;
    Span filter3 = num_span(d, sigma);
    filter3.scale = 3.0;
    filter3.text = format_number(3.0 * d.number_or_nan(sigma));
    const double ratio = d.number_or_nan(summary + "/three_sigma") / (3.0 * d.number_or_nan(sigma));
    f.rows.push_back({cell(s.label), cell(s.unit), cell({filter3}), three_sigma_cell(d, summary),
                      cell(format_number(ratio, 3))});
  }
  page.para(
      "The fine filter's predicted 3\u03C3 next to the scatter it actually achieved (ratio \u2248 "
      "1: the "
      "filter is honest about its error):");
  page.table(std::move(f));
}

/// "Gyro drift D_F and accelerometer bias K_a0 estimation" from the estimated blocks.
std::string states_heading(const std::vector<StateBlock>& blocks) {
  std::string h;
  for (std::size_t i = 0; i < blocks.size(); ++i)
    h += (i == 0                   ? ""
          : i + 1 == blocks.size() ? " and "
                                   : ", ") +
         blocks[i].title + " " + blocks[i].symbol;
  if (!h.empty()) h[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(h[0])));
  return h + " estimation";
}

void plots_section(Page& page, const JsonReader& d, const CaseFigures& figures) {
  namespace fb = figure_block;
  const bool kept = sample_run_kept(d);
  page.heading("figs", "Figs 3\u20138: one run (" +
                           (kept ? "run " + int_span(d, "/sample_run/run").text
                                 : std::string("no successful run")) +
                           ")");
  if (!kept) {
    std::vector<Span> why{text_span("No sample run to draw: ")};
    if (d.has("/sample_run/failure")) why.push_back(str_span(d, "/sample_run/failure"));
    why.push_back(text_span(". The figures below are empty."));
    page.para(why, "summary");
  }
  page.para(
      "The paper's Figs 3\u20135 (coarse) and 6\u20138 (fine) as |\u03B1|, |\u03B2|, |\u03B3| "
      "(about N, U, E; the paper's \u00A74.2 calls its \u03C6_z the azimuth, so its order may "
      "differ) of the first successful run on a log axis, with the filter's 3\u03C3 (black "
      "dashed) and, for scale, the bound each claim puts on the 3\u03C3 over the runs (red "
      "dashed: one run is not judged against it). A signed error dips where it crosses zero; "
      "the axis stops four decades below its largest value.",
      "note");
  page.figures(figures.in(fb::kSampleRun));
  page.heading("envelopes", "Monte Carlo 3\u03C3 envelopes");
  page.para(
      "3\u03C3 over the runs at each epoch (log scale) with its 95 % interval (shaded), the claim "
      "bounds (red dashed, labelled above at the left), the analytic coarse floors (grey dotted, "
      "labelled below at the right) and, in the fine phase, the filter's predicted 3\u03C3 "
      "(3 \u00D7 the mean of the filter's \u03C3, black dashed).",
      "note");
  page.figures(figures.in(fb::kEnvelopesCoarse));
  page.figures(figures.in(fb::kEnvelopesFine));
  page.heading("covariance", "Linear covariance analysis against the Monte Carlo");
  const std::string lc = "/covariance_analysis";
  if (d.has(lc + "/available") && !d.boolean(lc + "/available")) {
    std::vector<Span> why{text_span("No linear covariance analysis in this report")};
    if (d.has(lc + "/reason"))
      why.insert(why.end(), {text_span(": "), str_span(d, lc + "/reason")});
    why.push_back(text_span(". The figures show the Monte Carlo alone."));
    page.para(why, "summary");
  } else {
    page.para(
        "The first-order propagation of the true errors (docs/algorithm.md \u00A79, dashed) on "
        "the Monte Carlo's 3\u03C3 (solid) and its 95 % interval (shaded): where they agree the "
        "errors are linear and the covariance analysis can stand in for the Monte Carlo (sweeps, "
        "designs).",
        "note");
  }
  page.figures(figures.in(fb::kCovariance));
  page.heading("histograms", "Final errors over the runs");
  if (d.has("/per_run"))
    page.figures(figures.in(fb::kHistograms));
  else
    page.para(
        "The per-run values were not kept (a large run count, or `run --per-run no`): the "
        "statistics stream over the runs; `run --per-run yes` keeps them for these histograms.",
        "note");
  page.heading("states", states_heading(estimated_blocks(state_layout(d))));
  page.para(
      "Solid: Monte Carlo 3\u03C3 of truth \u2212 estimate; dashed: the filter's 3\u03C3 (3 \u00D7 "
      "mean \u03C3).",
      "note");
  page.figures(figures.in(fb::kStates));
}

void nees_section(Page& page, const JsonReader& d, const CaseFigures& figures) {
  page.heading("nees", "Filter consistency (NEES, and the filter's 3\u03C3 against the scatter)");
  const bool consistent = d.at("/phases/fine/nees/consistent").is_boolean() &&
                          d.at("/phases/fine/nees/consistent").get<bool>();
  Table t;
  t.head = {"mean NEES at t = " + format_number(d.number_or_nan("/phases/fine/t_s")) + " s", "dof",
            "95 % band for the mean of N \u03C7\u00B2(dof)", "consistent"};
  page.open("glance");
  page.open("glance-text");
  Span c{consistent ? "yes" : "NO", "/phases/fine/nees/consistent"};
  t.rows.push_back(
      {cell({num_span(d, "/phases/fine/nees/mean")}), cell({int_span(d, "/phases/fine/nees/dof")}),
       cell({text_span("["), num_span(d, "/phases/fine/nees/band95/0"), text_span(", "),
             num_span(d, "/phases/fine/nees/band95/1"), text_span("]")}),
       cell({c}, consistent ? "verdict v-pass" : "verdict v-fail")});
  page.table(std::move(t));
  page.para(
      "The fine verdicts rest on this check, each at its own epoch (its NEES is in the "
      "verdict table): outside the band a fine verdict is indeterminate unless the case sets "
      "/requirements/accept_inconsistent_filter.",
      "note");
  filter_honesty_table(page, d);
  page.close();
  page.figures(figures.in(figure_block::kNees));
  page.close();
}

/// "platalign 1.0.0 (git …), seed S, N of M runs succeeded": the page's provenance line.
std::vector<Span> provenance_spans(const JsonReader& d) {
  return {text_span("platalign "),
          str_span(d, "/tool/version"),
          text_span(", seed "),
          int_span(d, "/seed"),
          text_span(", "),
          int_span(d, "/runs/succeeded"),
          text_span(" of "),
          int_span(d, "/runs/requested"),
          text_span(" runs succeeded")};
}

void run_section(Page& page, const JsonReader& d) {
  page.heading("run", "Run: tool, seed, runs, performance");
  std::vector<Span> line = provenance_spans(d);
  line.insert(line.end(),
              {text_span(" in "), num_span(d, "/performance/wall_s"), text_span(" s.")});
  page.para(line);
  page.open("", "Tool, seed, runs, wall time, memory and the CVODE statistics");
  Table t;
  t.head = {"item", "value"};
  auto row = [&](const std::string& label, std::vector<Span> v) {
    t.rows.push_back({cell(label), cell(std::move(v))});
  };
  row("tool", {str_span(d, "/tool/name"), text_span(" "), str_span(d, "/tool/version")});
  if (d.has("/generated_utc")) row("generated (UTC)", {str_span(d, "/generated_utc")});
  row("case", {str_span(d, "/case/name")});
  if (d.has("/case/file")) row("case file", {str_span(d, "/case/file")});
  row("seed", {int_span(d, "/seed")});
  row("runs requested", {int_span(d, "/runs/requested")});
  row("runs succeeded", {int_span(d, "/runs/succeeded")});
  row("runs failed", {int_span(d, "/runs/failed")});
  row("wall time (s)", {num_span(d, "/performance/wall_s")});
  row("runs per second", {num_span(d, "/performance/runs_per_s")});
  if (d.has("/performance/threads")) row("threads", {int_span(d, "/performance/threads")});
  row("peak RSS (MB)", {num_span(d, "/performance/peak_rss_mb")});
  const std::string cv = "/performance/cvode";
  if (d.has(cv + "/integrator")) row("CVODE truth integrator", {str_span(d, cv + "/integrator")});
  for (const auto& [key, label] : std::vector<std::pair<std::string, std::string>>{
           {"steps", "CVODE steps"},
           {"rhs_evals", "CVODE right-hand-side evaluations"},
           {"error_test_failures", "CVODE error-test failures"},
           {"nonlinear_conv_failures", "CVODE nonlinear convergence failures"},
           {"solves", "CVODE solves"}})
    if (d.has(cv + "/" + key)) row(label + " (summed over runs)", {int_span(d, cv + "/" + key)});
  page.table(std::move(t));
  page.close();

  const std::size_t failed = d.size("/failed_runs");
  if (failed == 0) {
    page.para("No run failed.");
    return;
  }
  constexpr std::size_t kMaxListed = 200;
  page.para(std::to_string(failed) + " failed run(s)" +
            (failed > kMaxListed ? " (the first " + std::to_string(kMaxListed) + " listed)" : "") +
            ":");
  Table f;
  f.head = {"run", "reason"};
  for (std::size_t i = 0; i < std::min(failed, kMaxListed); ++i) {
    const std::string p = "/failed_runs/" + std::to_string(i);
    f.rows.push_back({cell({int_span(d, p + "/run")}), cell({str_span(d, p + "/reason")})});
  }
  page.table(std::move(f));
}

/// The numbers of the array at `ptr`: one when all are equal, else all of them.
std::vector<Span> vector_spans(const JsonReader& d, const std::string& ptr) {
  const std::size_t n = d.size(ptr);
  bool same = true;
  for (std::size_t i = 1; i < n; ++i)
    same = same && d.number(json_child(ptr, i)) == d.number(json_child(ptr, 0));
  std::vector<Span> out;
  for (std::size_t i = 0; i < (same ? std::min<std::size_t>(n, 1) : n); ++i) {
    if (i) out.push_back(text_span(", "));
    out.push_back(num_span(d, json_child(ptr, i)));
  }
  return out;
}

/// Every sensor term in data-sheet units, and the grade it came from.
void sensors_section(Page& page, const JsonReader& d) {
  if (!d.has("/sensors")) return;
  page.heading("sensors", "Sensors, in data-sheet units");
  if (d.has("/sensors/grade") && !d.at("/sensors/grade").is_null()) {
    std::vector<Span> g{
        text_span("Grade preset "), str_span(d, "/sensors/grade"),
        text_span(" (cases/grades/), overridden term by term by the case. Sources: ")};
    for (std::size_t i = 0; i < d.size("/sensors/grade_sources"); ++i) {
      if (i) g.push_back(text_span("; "));
      g.push_back(str_span(d, json_child("/sensors/grade_sources", i)));
    }
    g.push_back(text_span("."));
    page.para(g, "note");
  }
  page.open("", "The " + std::to_string(d.size("/sensors/terms")) +
                    " sensor terms and the two noises (mean, 1\u03C3, 3\u03C3, unit, source)");
  Table t;
  t.head = {"term", "key", "on", "mean", "1\u03C3", "3\u03C3", "unit", "given as"};
  for (std::size_t i = 0; i < d.size("/sensors/terms"); ++i) {
    const std::string p = json_child("/sensors/terms", i);
    t.rows.push_back({cell({str_span(d, p + "/name")}), cell({str_span(d, p + "/key")}),
                      cell(d.boolean(p + "/enabled") ? "on" : "off"),
                      cell(vector_spans(d, p + "/mean")), cell(vector_spans(d, p + "/sigma")),
                      cell(vector_spans(d, p + "/three_sigma")), cell({str_span(d, p + "/unit")}),
                      cell({str_span(d, p + "/given_as")})});
  }
  page.table(std::move(t));
  Table n;
  n.head = {"noise",           "on",      "density", "bandwidth (Hz)", "\u03C3 in that bandwidth",
            "the truth draws", "given as"};
  const std::string g = "/sensors/gyro_noise", a = "/sensors/accelerometer_noise";
  n.rows.push_back(
      {cell("gyro: angle random walk"), cell(d.boolean(g + "/enabled") ? "on" : "off"),
       cell({num_span(d, g + "/arw_deg_per_sqrt_h"), text_span(" \u00B0/\u221Ah = "),
             num_span(d, g + "/density_deg_per_h_per_sqrt_hz"), text_span(" (\u00B0/h)/\u221AHz")}),
       cell({num_span(d, g + "/bandwidth_hz")}),
       cell({num_span(d, g + "/sigma_in_bandwidth_deg_per_h"), text_span(" \u00B0/h")}),
       cell({num_span(d, g + "/held_sigma_deg_per_h"), text_span(" \u00B0/h held over each "),
             num_span(d, g + "/torque_period_s"), text_span(" s torque period")}),
       cell({str_span(d, g + "/given_as")})});
  n.rows.push_back({cell("accelerometer: velocity random walk"),
                    cell(d.boolean(a + "/enabled") ? "on" : "off"),
                    cell({num_span(d, a + "/vrw_ug_per_sqrt_hz"), text_span(" \u00B5g/\u221AHz")}),
                    cell({num_span(d, a + "/bandwidth_hz")}),
                    cell({num_span(d, a + "/sample_sigma_ug"), text_span(" \u00B5g")}),
                    cell({num_span(d, a + "/sample_sigma_ug"), text_span(" \u00B5g per "),
                          str_span(d, a + "/sample"), text_span(" sample")}),
                    cell({str_span(d, a + "/given_as")})});
  page.table(std::move(n));
  page.para(
      "Densities in the data-sheet convention \u03C3 = N\u221AB (docs/conventions.md, \"Sensor "
      "noise in data-sheet units\"): a gyro's rate noise is held over each torque period, "
      "\u03C3_T = N/\u221AT; an accelerometer's per-sample \u03C3 is used as given, or N/\u221AT "
      "from a VRW.",
      "note");
  page.close();
}

/// The tuning warnings, where a reader of the verdicts sees them.
void tuning_warnings_headline(Page& page, const JsonReader& d) {
  if (!d.has("/tuning/warnings") || d.size("/tuning/warnings") == 0) return;
  for (std::size_t i = 0; i < d.size("/tuning/warnings"); ++i) {
    Span warn{"\u26A0"};
    warn.hidden = true;
    warn.md_text = "\u26A0\uFE0F";
    page.para({warn, text_span(" Filter tuning: "), str_span(d, json_child("/tuning/warnings", i))},
              "summary");
  }
}

/// Every P0, Q, R value the filter used, against what the case's sensors say.
void tuning_section(Page& page, const JsonReader& d) {
  if (!d.has("/tuning")) return;
  page.heading("tuning", "Filter tuning");
  page.para({text_span("Each value is explicit in the case or from_sensors (derived from the "
                       "sensor model above and the coarse solver's prediction). An explicit value "
                       "more than a factor "),
             num_span(d, "/tuning/warning_factor"),
             text_span(" (in \u03C3) from the truth model's is a warning.")},
            "note");
  std::size_t warned = 0;
  for (std::size_t i = 0; i < d.size("/tuning/entries"); ++i)
    warned += d.text(json_child("/tuning/entries", i) + "/warning").empty() ? 0 : 1;
  page.open("", "The " + std::to_string(d.size("/tuning/entries")) + " P0, Q, R values (" +
                    std::to_string(warned) + " disagreeing with the truth model)");
  Table t;
  t.head = {"key", "used", "truth model", "unit", "source", "truth model from", "warning"};
  for (std::size_t i = 0; i < d.size("/tuning/entries"); ++i) {
    const std::string p = json_child("/tuning/entries", i);
    const bool warn = !d.text(p + "/warning").empty();
    t.rows.push_back({cell({str_span(d, p + "/key")}), cell({num_span(d, p + "/used")}),
                      cell({num_span(d, p + "/truth_model")}), cell({str_span(d, p + "/unit")}),
                      cell({str_span(d, p + "/source")}), cell({str_span(d, p + "/basis")}),
                      cell({text_span(warn ? "\u26A0 disagrees" : "")}, warn ? "v-fail" : "")});
  }
  page.table(std::move(t));
  page.close();
}

void assumptions_section(Page& page, const JsonReader& d) {
  page.heading("assumptions", "Assumptions ledger");
  const std::size_t n = d.size("/assumptions");
  if (n == 0) {
    page.para("The case states no assumptions.");
    return;
  }
  page.para("Every parameter the paper leaves unstated, with the value used and why.", "note");
  page.open("", "The " + std::to_string(n) + " assumptions");
  Table t;
  t.head = {"parameter", "value", "reason"};
  for (std::size_t i = 0; i < n; ++i) {
    const std::string p = "/assumptions/" + std::to_string(i);
    t.rows.push_back({cell({str_span(d, p + "/parameter")}), cell({str_span(d, p + "/value")}),
                      cell({str_span(d, p + "/reason")})});
  }
  page.table(std::move(t));
  page.close();
}

/// JSON as a person writes it: a value that fits in the line's remaining width on one
/// line (a vector, a small object), else one member per line, indented by two.
void compact_json(const nlohmann::json& j, std::size_t indent, std::size_t used, std::string& out) {
  constexpr std::size_t kWidth = 100;
  const std::string one = json_line(j);
  if ((!j.is_object() && !j.is_array()) || j.empty() || used + one.size() <= kWidth) {
    out += one;
    return;
  }
  const std::string pad(indent + 2, ' ');
  out += j.is_object() ? "{\n" : "[\n";
  std::size_t i = 0;
  for (auto it = j.begin(); it != j.end(); ++it, ++i) {
    out += pad;
    std::size_t u = pad.size();
    if (j.is_object()) {
      const std::string key = nlohmann::json(it.key()).dump() + ": ";
      out += key;
      u += key.size();
    }
    compact_json(it.value(), indent + 2, u + 1, out);
    out += i + 1 < j.size() ? ",\n" : "\n";
  }
  out += std::string(indent, ' ') + (j.is_object() ? "}" : "]");
}

void case_section(Page& page, const JsonReader& d) {
  page.heading("case", "Case echo");
  page.para("The complete merged case (file + defaults), in the file's units:", "note");
  std::string echo;
  compact_json(d.at("/case/echo"), 0, 0, echo);
  page.open("", "The case, " + std::to_string(std::count(echo.begin(), echo.end(), '\n') + 1) +
                    " lines of JSON");
  page.pre(echo);
  page.close();
}

}  // namespace

Page case_page(const JsonReader& d, const CaseFigures& figures, ReportOutcome& outcome) {
  Page page;
  page.title = "platalign validation report: " + d.text("/case/name");
  std::vector<Span> intro;
  if (d.has("/case/description")) intro.push_back(str_span(d, "/case/description"));
  if (!intro.empty()) page.para(intro);
  std::vector<Span> provenance = provenance_spans(d);
  provenance.push_back(text_span("."));
  page.para(provenance, "note");
  summary_section(page, d, figures);
  verdict_section(page, d, outcome);
  tuning_warnings_headline(page, d);
  if (paper_reference(d))
    table2_section(page, d);
  else
    results_section(page, d);
  solver_section(page, d);
  predictions_section(page, d);
  sensors_section(page, d);
  tuning_section(page, d);
  plots_section(page, d, figures);
  nees_section(page, d, figures);
  run_section(page, d);
  assumptions_section(page, d);
  case_section(page, d);
  return page;
}

}  // namespace platalign::report
