#include "eval/report_doc.h"

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/plot/plot.h"

namespace transteleop {

namespace {

std::string escape_html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// Escapes, then turns **x** into <b>x</b> and `x` into <code>x</code>.
std::string inline_html(const std::string& s) {
  const std::string e = escape_html(s);
  std::string out;
  bool bold = false, code = false;
  for (size_t i = 0; i < e.size(); ++i) {
    if (!code && e.compare(i, 2, "**") == 0) {
      out += bold ? "</b>" : "<b>";
      bold = !bold;
      ++i;
    } else if (e[i] == '`') {
      out += code ? "</code>" : "<code>";
      code = !code;
    } else {
      out += e[i];
    }
  }
  if (code) out += "</code>";
  if (bold) out += "</b>";
  return out;
}

std::string md_cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}


}  // namespace

void ReportDoc::heading(const std::string& text, int level) {
  TT_CHECK(level >= 1 && level <= 4, "heading level ", level);
  blocks_.push_back({.kind = ReportBlock::Kind::kHeading, .level = level, .text = text});
}

void ReportDoc::paragraph(const std::string& text) {
  blocks_.push_back({.kind = ReportBlock::Kind::kParagraph, .text = text});
}

void ReportDoc::table(std::vector<std::vector<std::string>> rows) {
  if (rows.empty()) throw Error("report table: no header row");
  for (size_t r = 1; r < rows.size(); ++r)
    if (rows[r].size() != rows[0].size())
      throw Error(str("report table '", rows[0][0], "': row ", r, " has ", rows[r].size(),
                      " cells, the header ", rows[0].size()));
  blocks_.push_back({.kind = ReportBlock::Kind::kTable, .rows = std::move(rows)});
}

void ReportDoc::figure(const std::string& file, const std::string& caption) {
  blocks_.push_back({.kind = ReportBlock::Kind::kFigure, .text = caption, .file = file});
}

void ReportDoc::pre(const std::string& text) {
  blocks_.push_back({.kind = ReportBlock::Kind::kPre, .text = text});
}

std::string ReportDoc::markdown() const {
  std::string s = "# " + title_ + "\n";
  for (const ReportBlock& b : blocks_) {
    s += "\n";
    switch (b.kind) {
      case ReportBlock::Kind::kHeading:
        s += std::string(size_t(b.level), '#') + " " + b.text + "\n";
        break;
      case ReportBlock::Kind::kParagraph:
        s += b.text + "\n";
        break;
      case ReportBlock::Kind::kTable:
        for (size_t r = 0; r < b.rows.size(); ++r) {
          s += "|";
          for (const std::string& c : b.rows[r]) {
            s += ' ';
            s += md_cell(c);
            s += " |";
          }
          s += "\n";
          if (r == 0) {
            s += "|";
            for (size_t c = 0; c < b.rows[0].size(); ++c) s += "---|";
            s += "\n";
          }
        }
        break;
      case ReportBlock::Kind::kFigure:
        s += "![" + b.text + "](" + b.file + ")\n\n*" + b.text + "*\n";
        break;
      case ReportBlock::Kind::kPre:
        s += "```\n" + b.text + (b.text.ends_with("\n") ? "" : "\n") + "```\n";
        break;
    }
  }
  return s;
}

std::string ReportDoc::html(const std::string& folder) const {
  std::string s =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
      escape_html(title_) +
      "</title>\n<style>\n"
      "body{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}\n"
      "table{border-collapse:collapse;margin:1em 0;font-size:0.9em}\n"
      "th,td{border:1px solid #bbb;padding:0.25em 0.5em;text-align:left}\n"
      "th{background:#eee}\nfigure{margin:1.5em 0}\nimg{max-width:100%}\n"
      "figcaption{font-style:italic;font-size:0.9em}\npre{background:#f4f4f4;padding:0.5em;"
      "overflow-x:auto}\n</style>\n</head>\n<body>\n<h1>" +
      escape_html(title_) + "</h1>\n";
  for (const ReportBlock& b : blocks_) {
    switch (b.kind) {
      case ReportBlock::Kind::kHeading: {
        const std::string tag(1, char('0' + b.level));
        s += "<h";
        s += tag;
        s += '>';
        s += inline_html(b.text);
        s += "</h";
        s += tag;
        s += ">\n";
        break;
      }
      case ReportBlock::Kind::kParagraph:
        s += "<p>" + inline_html(b.text) + "</p>\n";
        break;
      case ReportBlock::Kind::kTable:
        s += "<table>\n";
        for (size_t r = 0; r < b.rows.size(); ++r) {
          const char* cell = r == 0 ? "th" : "td";
          s += "<tr>";
          for (const std::string& c : b.rows[r])
            s += std::string("<") + cell + ">" + inline_html(c) + "</" + cell + ">";
          s += "</tr>\n";
        }
        s += "</table>\n";
        break;
      case ReportBlock::Kind::kFigure:
        s += "<figure><img src=\"" + plot::embed_png_data_uri(folder + "/" + b.file) +
             "\" alt=\"" + escape_html(b.text) + "\"><figcaption>" + inline_html(b.text) +
             "</figcaption></figure>\n";
        break;
      case ReportBlock::Kind::kPre:
        s += "<pre>" + escape_html(b.text) + "</pre>\n";
        break;
    }
  }
  s += "</body>\n</html>\n";
  return s;
}

void write_text_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f) throw Error(str("'", tmp, "': cannot write (is the disk full?)"));
  }
  std::filesystem::rename(tmp, path);
}

void write_report_doc(const std::string& folder, const ReportDoc& doc) {
  // Both texts first, so a missing figure leaves neither file half-updated.
  const std::string md = doc.markdown(), html = doc.html(folder);
  std::filesystem::create_directories(folder);
  write_text_atomically(folder + "/report.md", md);
  write_text_atomically(folder + "/report.html", html);
}

}  // namespace transteleop
