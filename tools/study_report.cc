#include "tools/study_report.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "tools/html_report.h"
#include "tools/study_cells.h"
#include "tools/study_plots.h"
#include "tools/study_stats.h"
#include "tools/text_table.h"

namespace perch::tools {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

// Cell records by flight and pipeline (all repetitions).
using Records = std::map<std::pair<int, int>, std::vector<CellRecord>>;

Records ReadRecords(const StudySpec& spec, const fs::path& dir) {
  Records records;
  for (const StudyCell& cell : spec.cells) {
    const std::optional<CellRecord> record = ReadCellRecord(dir, cell);
    if (record && record->ok) records[{cell.flight, cell.pipeline}].push_back(*record);
  }
  return records;
}

std::vector<std::string> Groups(const StudySpec& spec) {
  std::vector<std::string> groups;
  for (const StudyFlight& flight : spec.flights) {
    if (std::find(groups.begin(), groups.end(), flight.group) == groups.end()) {
      groups.push_back(flight.group);
    }
  }
  return groups;
}

// The metric of one flight and pipeline, averaged over its repetitions; nullopt if none.
std::optional<double> Value(const Records& records, int flight, int pipeline,
                            const std::string& metric) {
  const auto it = records.find({flight, pipeline});
  if (it == records.end()) return std::nullopt;
  double sum = 0.0;
  int n = 0;
  for (const CellRecord& record : it->second) {
    const auto m = record.metrics.find(metric);
    if (m == record.metrics.end()) continue;
    sum += m->second;
    ++n;
  }
  if (n == 0) return std::nullopt;
  return sum / n;
}

std::vector<int> FlightsOf(const StudySpec& spec, const std::string& group) {
  std::vector<int> flights;
  for (size_t f = 0; f < spec.flights.size(); ++f) {
    if (spec.flights[f].group == group) flights.push_back(static_cast<int>(f));
  }
  return flights;
}

std::vector<double> Values(const StudySpec& spec, const Records& records, const std::string& group,
                           int pipeline, const std::string& metric) {
  std::vector<double> values;
  for (int f : FlightsOf(spec, group)) {
    if (const auto v = Value(records, f, pipeline, metric)) values.push_back(*v);
  }
  return values;
}

std::string Number(double value) {
  if (!std::isfinite(value)) return "";
  std::ostringstream text;
  text.precision(6);
  text << value;
  return text.str();
}

// A file-name part: letters, digits, '.', '-' and '_' kept, the rest '_'.
std::string FileSafe(const std::string& name) {
  std::string safe = name;
  for (char& c : safe) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '_') c = '_';
  }
  return safe;
}

std::string LatexEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '_' || c == '%' || c == '&' || c == '#' || c == '$' || c == '{' || c == '}') {
      out += '\\';
    }
    out += c;
  }
  return out;
}

struct SummaryRow {
  std::string group, pipeline, metric;
  Summary summary;
};

struct ComparisonRow {
  std::string group, pipeline, baseline, metric;
  PairedComparison comparison;
};

std::vector<SummaryRow> SummaryRows(const StudySpec& spec, const Records& records) {
  std::vector<SummaryRow> rows;
  for (const std::string& group : Groups(spec)) {
    for (size_t p = 0; p < spec.pipelines.size(); ++p) {
      for (const std::string& metric : StudyMetricNames()) {
        const std::vector<double> values =
            Values(spec, records, group, static_cast<int>(p), metric);
        if (!values.empty())
          rows.push_back({group, spec.pipelines[p].id, metric, Summarize(values)});
      }
    }
  }
  return rows;
}

std::vector<ComparisonRow> ComparisonRows(const StudySpec& spec, const Records& records) {
  std::vector<ComparisonRow> rows;
  const int b = spec.baseline;
  for (const std::string& group : Groups(spec)) {
    for (size_t p = 0; p < spec.pipelines.size(); ++p) {
      if (static_cast<int>(p) == b) continue;
      for (const std::string& metric : spec.config.compare) {
        std::vector<double> base, other;
        for (int f : FlightsOf(spec, group)) {
          const auto x = Value(records, f, b, metric);
          const auto y = Value(records, f, static_cast<int>(p), metric);
          if (!x || !y) continue;
          base.push_back(*x);
          other.push_back(*y);
        }
        if (base.empty()) continue;
        rows.push_back({group, spec.pipelines[p].id, spec.pipelines[b].id, metric,
                        ComparePaired(base, other)});
      }
    }
  }
  return rows;
}

void WriteCellsCsv(const StudySpec& spec, const fs::path& dir, const fs::path& path) {
  std::ostringstream csv;
  csv << "cell,flight,group,seed,pipeline,repetition,status,wall_s";
  for (const std::string& metric : StudyMetricNames()) csv << "," << metric;
  csv << "\n";
  for (const StudyCell& cell : spec.cells) {
    const StudyFlight& flight = spec.flights[cell.flight];
    const std::optional<CellRecord> record = ReadCellRecord(dir, cell);
    csv << cell.id << "," << flight.id << "," << flight.group << "," << flight.seed << ","
        << spec.pipelines[cell.pipeline].id << "," << cell.repetition + 1 << ","
        << (!record      ? "pending"
            : record->ok ? "ok"
                         : "failed")
        << "," << (record ? Number(record->wall_s) : "");
    for (const std::string& metric : StudyMetricNames()) {
      const bool has = record && record->metrics.count(metric) > 0;
      csv << "," << (has ? Number(record->metrics.at(metric)) : "");
    }
    csv << "\n";
  }
  core::WriteFileAtomic(path, csv.str());
}

// Returns the rows as written to summary.json.
Json WriteSummary(const std::vector<SummaryRow>& rows, const fs::path& results) {
  std::ostringstream csv, md, tex;
  Json json = Json::array();
  csv << "group,pipeline,metric,n,mean,std,median,min,max\n";
  tex << "\\begin{tabular}{lllrrrrrr}\n\\hline\ngroup & pipeline & metric & n & mean & std & "
         "median & min & max \\\\\n\\hline\n";
  md << "| group | pipeline | metric | n | mean | std | median | min | max |\n"
     << "|---|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const SummaryRow& r : rows) {
    const Summary& s = r.summary;
    const std::vector<std::string> numbers = {std::to_string(s.n), Number(s.mean), Number(s.std),
                                              Number(s.median),    Number(s.min),  Number(s.max)};
    csv << r.group << "," << r.pipeline << "," << r.metric;
    md << "| " << r.group << " | " << r.pipeline << " | " << r.metric;
    tex << LatexEscape(r.group) << " & " << LatexEscape(r.pipeline) << " & "
        << LatexEscape(r.metric);
    for (const std::string& number : numbers) {
      csv << "," << number;
      md << " | " << number;
      tex << " & " << number;
    }
    csv << "\n";
    md << " |\n";
    tex << " \\\\\n";
    json.push_back({{"group", r.group},
                    {"pipeline", r.pipeline},
                    {"metric", r.metric},
                    {"n", s.n},
                    {"mean", s.mean},
                    {"std", s.std},
                    {"median", s.median},
                    {"min", s.min},
                    {"max", s.max}});
  }
  tex << "\\hline\n\\end{tabular}\n";
  core::WriteFileAtomic(results / "summary.csv", csv.str());
  core::WriteFileAtomic(results / "summary.md", md.str());
  core::WriteFileAtomic(results / "summary.tex", tex.str());
  core::WriteFileAtomic(results / "summary.json", json.dump(2) + "\n");
  return json;
}

// Returns the rows as written to comparisons.json.
Json WriteComparisons(const std::vector<ComparisonRow>& rows, const fs::path& results) {
  std::ostringstream csv, md, tex;
  Json json = Json::array();
  const std::string header =
      "n,mean_difference,ci_low,ci_high,median_difference,wins,wilcoxon_w,wilcoxon_p";
  csv << "group,pipeline,baseline,metric," << header << "\n";
  md << "| group | pipeline | baseline | metric | n | mean diff | 95 % CI | median diff | wins | "
        "Wilcoxon p |\n|---|---|---|---|---:|---:|---|---:|---:|---:|\n";
  tex << "\\begin{tabular}{llllrrlrrr}\n\\hline\ngroup & pipeline & baseline & metric & n & mean "
         "diff & 95\\% CI & median diff & wins & $p$ \\\\\n\\hline\n";
  for (const ComparisonRow& r : rows) {
    const PairedComparison& c = r.comparison;
    csv << r.group << "," << r.pipeline << "," << r.baseline << "," << r.metric << "," << c.n << ","
        << Number(c.mean_difference) << "," << Number(c.ci_low) << "," << Number(c.ci_high) << ","
        << Number(c.median_difference) << "," << c.wins << "," << Number(c.wilcoxon_statistic)
        << "," << Number(c.wilcoxon_p) << "\n";
    const std::string ci = "[" + Number(c.ci_low) + ", " + Number(c.ci_high) + "]";
    const std::string wins = std::to_string(c.wins) + "/" + std::to_string(c.n);
    md << "| " << r.group << " | " << r.pipeline << " | " << r.baseline << " | " << r.metric
       << " | " << c.n << " | " << Number(c.mean_difference) << " | " << ci << " | "
       << Number(c.median_difference) << " | " << wins << " | " << Number(c.wilcoxon_p)
       << (c.exact ? "" : " (normal)") << " |\n";
    tex << LatexEscape(r.group) << " & " << LatexEscape(r.pipeline) << " & "
        << LatexEscape(r.baseline) << " & " << LatexEscape(r.metric) << " & " << c.n << " & "
        << Number(c.mean_difference) << " & " << ci << " & " << Number(c.median_difference) << " & "
        << wins << " & " << Number(c.wilcoxon_p) << " \\\\\n";
    json.push_back({{"group", r.group},
                    {"pipeline", r.pipeline},
                    {"baseline", r.baseline},
                    {"metric", r.metric},
                    {"n", c.n},
                    {"mean_difference", c.mean_difference},
                    {"ci_low", c.ci_low},
                    {"ci_high", c.ci_high},
                    {"median_difference", c.median_difference},
                    {"wins", c.wins},
                    {"wilcoxon_w", c.wilcoxon_statistic},
                    {"wilcoxon_p", std::isfinite(c.wilcoxon_p) ? Json(c.wilcoxon_p) : Json()},
                    {"exact", c.exact}});
  }
  tex << "\\hline\n\\end{tabular}\n";
  core::WriteFileAtomic(results / "comparisons.csv", csv.str());
  core::WriteFileAtomic(results / "comparisons.md", md.str());
  core::WriteFileAtomic(results / "comparisons.tex", tex.str());
  core::WriteFileAtomic(results / "comparisons.json", json.dump(2) + "\n");
  return json;
}

// A point of a line plot: the mean of `values` at x, with their range as the band.
void AddMeanAndRange(double x, const std::vector<double>& values, LinePlotSeries* series) {
  const Summary s = Summarize(values);
  series->x.push_back(x);
  series->y.push_back(s.mean);
  series->y_low.push_back(s.min);
  series->y_high.push_back(s.max);
}

// Keyframe ATE over time per pipeline: each seed's errors averaged in 1 s bins, then the
// mean and range over seeds per bin.
void WriteErrorOverTime(const StudySpec& spec, const Records& records, const std::string& group,
                        const fs::path& results) {
  LinePlot plot{group + ": keyframe ATE over time",
                "time since the first keyframe [s]",
                "keyframe translation error [m]",
                {},
                false};
  for (size_t p = 0; p < spec.pipelines.size(); ++p) {
    std::map<int, std::vector<double>> by_bin;  // bin -> per-seed means
    for (int f : FlightsOf(spec, group)) {
      const auto it = records.find({f, static_cast<int>(p)});
      if (it == records.end()) continue;
      std::map<int, std::pair<double, int>> bins;  // bin -> sum, count
      for (const auto& [t_s, error] : it->second.front().keyframe_errors) {
        auto& bin = bins[static_cast<int>(std::floor(t_s))];
        bin.first += error;
        ++bin.second;
      }
      for (const auto& [bin, sum] : bins) by_bin[bin].push_back(sum.first / sum.second);
    }
    LinePlotSeries series{spec.pipelines[p].id, {}, {}, {}, {}};
    for (const auto& [bin, means] : by_bin) {
      AddMeanAndRange(bin + 0.5, means, &series);
    }
    if (!series.x.empty()) plot.series.push_back(series);
  }
  if (!plot.series.empty()) {
    WriteLinePlot(plot, results / ("ate-over-time-" + FileSafe(group) + ".png"));
  }
}

// A compared metric against each swept numeric parameter, one series per flight group.
void WriteSweepPlots(const StudySpec& spec, const Records& records, const fs::path& results) {
  std::map<std::string, std::vector<int>> sweeps;  // entry name -> its pipelines
  for (size_t p = 0; p < spec.pipelines.size(); ++p) {
    const StudyPipeline& pipeline = spec.pipelines[p];
    if (pipeline.sweep_key.empty()) continue;
    sweeps[pipeline.id.substr(0, pipeline.id.find('['))].push_back(static_cast<int>(p));
  }
  for (const auto& [name, pipelines] : sweeps) {
    std::vector<double> x;
    for (int p : pipelines) {
      char* end = nullptr;
      const std::string& text = spec.pipelines[p].sweep_value;
      const double value = std::strtod(text.c_str(), &end);
      if (end != text.c_str() + text.size() || !std::isfinite(value)) break;
      x.push_back(value);
    }
    if (x.size() != pipelines.size() || x.size() < 2) continue;  // not numeric
    const bool log_x =
        *std::min_element(x.begin(), x.end()) > 0.0 &&
        *std::max_element(x.begin(), x.end()) > 100.0 * *std::min_element(x.begin(), x.end());
    for (const std::string& metric : spec.config.compare) {
      LinePlot plot{
          name + ": " + metric, spec.pipelines[pipelines[0]].sweep_key, metric, {}, log_x};
      for (const std::string& group : Groups(spec)) {
        LinePlotSeries series{group, {}, {}, {}, {}};
        for (size_t k = 0; k < pipelines.size(); ++k) {
          const std::vector<double> values = Values(spec, records, group, pipelines[k], metric);
          if (values.empty()) continue;
          AddMeanAndRange(x[k], values, &series);
        }
        if (!series.x.empty()) plot.series.push_back(series);
      }
      if (!plot.series.empty()) {
        WriteLinePlot(plot, results / ("sweep-" + FileSafe(name + "-" + metric) + ".png"));
      }
    }
  }
}

void WritePlots(const StudySpec& spec, const Records& records, const fs::path& results) {
  for (const std::string& group : Groups(spec)) {
    for (const std::string& metric : spec.config.compare) {
      BoxPlot box{group + ": " + metric + " over seeds", metric, {}};
      for (size_t p = 0; p < spec.pipelines.size(); ++p) {
        box.groups.push_back(
            {spec.pipelines[p].id, Values(spec, records, group, static_cast<int>(p), metric)});
      }
      WriteBoxPlot(box, results / (FileSafe(metric + "-" + group) + ".png"));
    }
    LinePlot drift{
        group + ": keyframe drift", "segment length [m]", "translation drift [%]", {}, true};
    for (size_t p = 0; p < spec.pipelines.size(); ++p) {
      std::map<double, std::vector<double>> by_length;
      for (int f : FlightsOf(spec, group)) {
        const auto it = records.find({f, static_cast<int>(p)});
        if (it == records.end()) continue;
        for (const auto& [length, percent] : it->second.front().drift_by_length) {
          by_length[length].push_back(percent);
        }
      }
      LinePlotSeries series{spec.pipelines[p].id, {}, {}, {}, {}};
      for (const auto& [length, percents] : by_length) {
        AddMeanAndRange(length, percents, &series);
      }
      if (!series.x.empty()) drift.series.push_back(series);
    }
    if (!drift.series.empty()) {
      WriteLinePlot(drift, results / ("drift-" + FileSafe(group) + ".png"));
    }
    WriteErrorOverTime(spec, records, group, results);
  }
  WriteSweepPlots(spec, records, results);
}

// report.html: the summary and comparison tables (from the rows of their JSON files) and
// every plot of the results folder.
void WriteHtml(const StudySpec& spec, const StudyProgress& progress, const Json& summary,
               const Json& comparisons, const fs::path& results) {
  std::string body = "<p>" + std::to_string(progress.ok) + " cells ok, " +
                     std::to_string(progress.failed) + " failed, " +
                     std::to_string(progress.pending) + " pending; baseline " +
                     HtmlEscape(spec.pipelines[spec.baseline].id) + ".</p>\n<h2>Summary</h2>\n" +
                     HtmlRowsTable(summary, "summary.json", "",
                                   {{"group", "/group"},
                                    {"pipeline", "/pipeline"},
                                    {"metric", "/metric"},
                                    {"n", "/n"},
                                    {"mean", "/mean"},
                                    {"std", "/std"},
                                    {"median", "/median"},
                                    {"min", "/min"},
                                    {"max", "/max"}});
  body += "<h2>Paired comparisons with the baseline</h2>\n" +
          HtmlRowsTable(comparisons, "comparisons.json", "",
                        {{"group", "/group"},
                         {"pipeline", "/pipeline"},
                         {"baseline", "/baseline"},
                         {"metric", "/metric"},
                         {"n", "/n"},
                         {"mean diff", "/mean_difference"},
                         {"95 % CI low", "/ci_low"},
                         {"95 % CI high", "/ci_high"},
                         {"median diff", "/median_difference"},
                         {"wins", "/wins"},
                         {"Wilcoxon p", "/wilcoxon_p"}});
  std::vector<fs::path> plots;
  for (const fs::directory_entry& entry : fs::directory_iterator(results)) {
    if (entry.path().extension() == ".png") plots.push_back(entry.path());
  }
  std::sort(plots.begin(), plots.end());
  body += "<h2>Plots</h2>\n";
  for (const fs::path& plot : plots) body += HtmlPngFigure(plot, plot.filename().string());
  core::WriteFileAtomic(results / "report.html", HtmlPage("perch study " + spec.config.name, body));
}

void RemoveOldPlots(const fs::path& results) {
  for (const fs::directory_entry& entry : fs::directory_iterator(results)) {
    if (entry.path().extension() == ".png") fs::remove(entry.path());
  }
}

}  // namespace

StudyProgress CountCells(const StudySpec& spec, const fs::path& dir) {
  StudyProgress progress;
  for (const StudyCell& cell : spec.cells) {
    const std::optional<CellRecord> record = ReadCellRecord(dir, cell);
    ++(!record ? progress.pending : record->ok ? progress.ok : progress.failed);
  }
  return progress;
}

void CollectStudy(const StudySpec& spec, const fs::path& dir, std::ostream& out) {
  const fs::path results = dir / "results";
  std::error_code error;
  fs::create_directories(results, error);
  if (error) throw core::OutputError("cannot create " + results.string() + ": " + error.message());
  const Records records = ReadRecords(spec, dir);
  WriteCellsCsv(spec, dir, results / "cells.csv");
  const std::vector<SummaryRow> summary = SummaryRows(spec, records);
  const std::vector<ComparisonRow> comparisons = ComparisonRows(spec, records);
  const Json summary_json = WriteSummary(summary, results);
  const Json comparisons_json = WriteComparisons(comparisons, results);
  RemoveOldPlots(results);  // report.html shows every plot in the folder
  WritePlots(spec, records, results);
  const StudyProgress progress = CountCells(spec, dir);
  WriteHtml(spec, progress, summary_json, comparisons_json, results);

  out << "study " << spec.config.name << ": " << progress.ok << " cells ok, " << progress.failed
      << " failed, " << progress.pending << " pending\n";
  for (const std::string& metric : spec.config.compare) {
    TextTable table({"group", "pipeline", "n", metric + " mean", "std", "median", "min", "max"},
                    "llrrrrrr");
    bool any = false;
    for (const SummaryRow& r : summary) {
      if (r.metric != metric) continue;
      any = true;
      const Summary& s = r.summary;
      table.Row({r.group, r.pipeline, std::to_string(s.n), Number(s.mean), Number(s.std),
                 Number(s.median), Number(s.min), Number(s.max)});
    }
    if (any) table.Print(out);
  }
  if (!comparisons.empty()) {
    TextTable table({"group", "pipeline", "vs", "metric", "n", "mean diff", "95 % CI", "wins", "p"},
                    "llllrrlrr");
    for (const ComparisonRow& r : comparisons) {
      const PairedComparison& c = r.comparison;
      table.Row({r.group, r.pipeline, r.baseline, r.metric, std::to_string(c.n),
                 Number(c.mean_difference), "[" + Number(c.ci_low) + ", " + Number(c.ci_high) + "]",
                 std::to_string(c.wins) + "/" + std::to_string(c.n), Number(c.wilcoxon_p)});
    }
    table.Print(out);
  }
  out << "results in " << results.string() << "/\n";
}

}  // namespace perch::tools
