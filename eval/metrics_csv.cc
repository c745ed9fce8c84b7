// The CSV files of eval/metrics.h: REPORT/metrics.csv and a run's per-frame errors (the cache).
#include <charconv>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "eval/metrics.h"
#include "render/shadow_builtin.h"

namespace transteleop {

namespace {

// Shortest text that reads back as the same double.
std::string number_text(double v) {
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, v);
  TT_CHECK(r.ec == std::errc(), "to_chars of ", v);
  return std::string(buf, r.ptr);
}

// A field as RFC 4180 writes it: quoted, with doubled quotes, when it holds ',', '"' or a newline.
std::string field_text(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

// One line's fields (quoted fields as RFC 4180; a quoted field does not span lines here).
std::vector<std::string> split_fields(const std::string& line, const std::string& where) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"' && fields.back().empty()) {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  if (quoted)
    throw Error(
        str(where, ": a quoted field is not closed; expected a '\"' before the line's end"));
  return fields;
}

double parse_number(const std::string& text, const std::string& where, const std::string& field) {
  double v = 0;
  const char* end = text.data() + text.size();
  const std::from_chars_result r = std::from_chars(text.data(), end, v);
  if (text.empty() || r.ec != std::errc() || r.ptr != end)
    throw Error(str(where, ": field '", field, "' is '", text, "'; expected a number"));
  return v;
}

std::string join(const std::vector<std::string>& fields) {
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) line += ',';
    line += field_text(fields[i]);
  }
  return line;
}

// The lines of a CSV file without their line ends; Error when it cannot be read.
std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(str("'", path, "': cannot open for reading"));
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw Error(str("'", path, "': cannot write"));
}

const std::vector<std::string> kMetricsHeader = {"run", "metric", "unit", "value", "lo", "hi"};
const std::vector<std::string> kKeypointColumns = {
    "max_keypoint_axis_error_mm", "max_keypoint_error_mm", "mean_keypoint_error_mm"};

}  // namespace

std::vector<MetricRow> metric_rows(const std::vector<RunMetrics>& runs) {
  std::vector<MetricRow> rows;
  for (const RunMetrics& r : runs)
    for (const Metric& m : r.metrics) rows.push_back({r.run, m});
  return rows;
}

void write_metrics_csv(const std::string& path, const std::vector<MetricRow>& rows) {
  std::string text = join(kMetricsHeader) + "\n";
  for (const MetricRow& r : rows) {
    text += join({r.run, r.metric.name, r.metric.unit, number_text(r.metric.value),
                  number_text(r.metric.lo), number_text(r.metric.hi)});
    text += '\n';
  }
  write_text(path, text);
}

std::vector<MetricRow> read_metrics_csv(const std::string& path) {
  const std::vector<std::string> lines = read_lines(path);
  if (lines.empty() || split_fields(lines[0], path + ":1") != kMetricsHeader)
    throw Error(str("'", path, "' line 1: expected the header '", join(kMetricsHeader),
                    "', found '", lines.empty() ? std::string("(empty file)") : lines[0], "'"));
  std::vector<MetricRow> rows;
  for (size_t n = 1; n < lines.size(); ++n) {
    if (lines[n].empty()) continue;
    const std::string where = str("'", path, "' line ", n + 1);
    const std::vector<std::string> f = split_fields(lines[n], where);
    if (f.size() != kMetricsHeader.size())
      throw Error(str(where, ": ", f.size(), " fields; expected ", kMetricsHeader.size(), " (",
                      join(kMetricsHeader), ")"));
    rows.push_back({f[0],
                    {f[1], f[2], parse_number(f[3], where, "value"),
                     parse_number(f[4], where, "lo"), parse_number(f[5], where, "hi")}});
  }
  return rows;
}

void write_frame_errors_csv(const std::string& path, const FrameErrors& e) {
  std::vector<std::string> header = {"frame"};
  header.insert(header.end(), e.joint_names.begin(), e.joint_names.end());
  header.insert(header.end(), kKeypointColumns.begin(), kKeypointColumns.end());
  if (!e.image_error_mm.empty()) header.push_back("image_error_mm");
  std::string text = join(header) + "\n";
  const size_t J = e.joint_names.size();
  for (int64_t i = 0; i < e.frames; ++i) {
    const size_t f = size_t(i);
    text += std::to_string(i);
    for (size_t j = 0; j < J; ++j) {
      text += ',';
      text += number_text(e.abs_joint_error_rad[f * J + j]);
    }
    for (double v : {e.max_keypoint_axis_error_mm[f], e.max_keypoint_error_mm[f],
                     e.mean_keypoint_error_mm[f]}) {
      text += ',';
      text += number_text(v);
    }
    if (!e.image_error_mm.empty()) {
      text += ',';
      text += number_text(e.image_error_mm[f]);
    }
    text += '\n';
  }
  write_text(path, text);
}

FrameErrors read_frame_errors_csv(const std::string& path) {
  const std::vector<std::string> lines = read_lines(path);
  if (lines.empty())
    throw Error(str("'", path, "': empty; expected a header line and one line per frame"));
  const std::vector<std::string> header = split_fields(lines[0], path + " line 1");
  // frame, 22 joints, 3 keypoint columns, optional image error.
  constexpr size_t kJoints = 22;
  const size_t fixed = 1 + kJoints + kKeypointColumns.size();
  const bool has_image = header.size() == fixed + 1 && header.back() == "image_error_mm";
  if (header.size() != fixed && !has_image)
    throw Error(str("'", path, "' line 1: ", header.size(),
                    " columns; expected frame, the 22 joints, ", join(kKeypointColumns),
                    " and optionally image_error_mm"));
  if (header[0] != "frame")
    throw Error(str("'", path, "' line 1: column 1 is '", header[0], "'; expected 'frame'"));
  for (size_t k = 0; k < kKeypointColumns.size(); ++k)
    if (header[1 + kJoints + k] != kKeypointColumns[k])
      throw Error(str("'", path, "' line 1: column ", 2 + kJoints + k, " is '",
                      header[1 + kJoints + k], "'; expected '", kKeypointColumns[k], "'"));
  FrameErrors e;
  e.joint_names.assign(header.begin() + 1, header.begin() + 1 + kJoints);
  const std::vector<std::string> release = shadow_release_joint_names();
  for (size_t j = 0; j < kJoints; ++j)
    if (e.joint_names[j] != release[j].substr(3))
      throw Error(str("'", path, "' line 1: column ", 2 + j, " is '", e.joint_names[j],
                      "'; expected '", release[j].substr(3),
                      "' (docs/paper_facts.md section 3 order)"));
  for (size_t n = 1; n < lines.size(); ++n) {
    if (lines[n].empty()) continue;
    const std::string where = str("'", path, "' line ", n + 1);
    const std::vector<std::string> f = split_fields(lines[n], where);
    if (f.size() != header.size())
      throw Error(
          str(where, ": ", f.size(), " fields; expected ", header.size(), " as the header"));
    if (parse_number(f[0], where, "frame") != double(e.frames))
      throw Error(
          str(where, ": field 'frame' is '", f[0], "'; expected ", e.frames, " (frames in order)"));
    for (size_t j = 0; j < kJoints; ++j)
      e.abs_joint_error_rad.push_back(parse_number(f[1 + j], where, header[1 + j]));
    e.max_keypoint_axis_error_mm.push_back(
        parse_number(f[1 + kJoints], where, kKeypointColumns[0]));
    e.max_keypoint_error_mm.push_back(parse_number(f[2 + kJoints], where, kKeypointColumns[1]));
    e.mean_keypoint_error_mm.push_back(parse_number(f[3 + kJoints], where, kKeypointColumns[2]));
    if (has_image)
      e.image_error_mm.push_back(parse_number(f[4 + kJoints], where, "image_error_mm"));
    ++e.frames;
  }
  if (e.frames == 0)
    throw Error(str("'", path, "': no frames; expected one line per frame after the header"));
  recompute_max_joint_errors(&e);
  return e;
}

}  // namespace transteleop
