// A report as a list of blocks (headings, paragraphs, tables, figures, preformatted text),
// written twice from the same blocks: REPORT/report.md (figures linked as files beside it) and
// a self-contained REPORT/report.html (figures embedded as data URIs, core/plot/plot.h), so the
// two never disagree.
#pragma once

#include <string>
#include <vector>

namespace transteleop {

struct ReportBlock {
  enum class Kind { kHeading, kParagraph, kTable, kFigure, kPre };
  Kind kind = Kind::kParagraph;
  int level = 2;                               // kHeading: 1..4
  std::string text = "";                       // heading, paragraph, pre text; figure caption
  std::vector<std::vector<std::string>> rows = {};  // kTable: the first row is the header
  std::string file = "";                       // kFigure: PNG, relative to the report folder
};

class ReportDoc {
 public:
  explicit ReportDoc(std::string title) : title_(std::move(title)) {}
  void heading(const std::string& text, int level = 2);
  // Plain text with two marks: **bold** and `code` (<b> and <code> in HTML).
  void paragraph(const std::string& text);
  // Error when a row's cell count differs from the header's.
  void table(std::vector<std::vector<std::string>> rows);
  void figure(const std::string& file, const std::string& caption);
  void pre(const std::string& text);

  const std::string& title() const { return title_; }
  const std::vector<ReportBlock>& blocks() const { return blocks_; }

  std::string markdown() const;
  // Reads each figure from `folder` (Error naming a missing or non-PNG figure).
  std::string html(const std::string& folder) const;

 private:
  std::string title_;
  std::vector<ReportBlock> blocks_;
};

// Writes `text` to path + ".tmp", then renames it to `path`, so a reader never sees half a file.
// Error naming the file when it cannot be written. eval/'s one way to write its text files.
void write_text_atomically(const std::string& path, const std::string& text);

// Writes folder/report.md and folder/report.html (each through a temporary file and a rename).
void write_report_doc(const std::string& folder, const ReportDoc& doc);

}  // namespace transteleop
