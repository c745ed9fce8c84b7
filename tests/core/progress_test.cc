#include "core/progress.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace transteleop {
namespace {

std::string contents(FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string text;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), f)) > 0) text.append(buffer, n);
  return text;
}

TEST(ProgressBar, LogStyleDoesNotSpam) {
  FILE* f = std::tmpfile();
  {
    ProgressBar bar("generate", 100000, "pairs", f, ProgressStyle::kLog);
    for (int i = 0; i < 100000; ++i) bar.advance();
    EXPECT_EQ(bar.done(), 100000);
  }  // finish() from the destructor
  const std::string text = contents(f);
  std::fclose(f);
  // A fast run crosses every 10% within 10 s: only the final line.
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_NE(text.find("generate: 100000 pairs in 0:00:0"), std::string::npos) << text;
  EXPECT_NE(text.find("pairs/s"), std::string::npos) << text;
}

TEST(ProgressBar, TerminalStyleRedrawsInPlaceAtMostTenTimesASecond) {
  FILE* f = std::tmpfile();
  ProgressBar bar("inspect", 50, "pairs", f, ProgressStyle::kTerminal);
  for (int i = 0; i < 50; ++i) bar.advance();
  const int during = bar.lines_printed();
  bar.finish();
  bar.finish();  // idempotent
  const std::string text = contents(f);
  std::fclose(f);
  EXPECT_LE(during, 1);  // 50 advances in well under 0.1 s
  EXPECT_EQ(bar.lines_printed(), during + 1);
  EXPECT_EQ(text.front(), '\r');
  EXPECT_EQ(text.back(), '\n');
  EXPECT_NE(text.find("inspect: 50 pairs"), std::string::npos) << text;
}

TEST(ProgressBar, SilentPrintsNothingAndDurationsFormat) {
  FILE* f = std::tmpfile();
  {
    ProgressBar bar("x", 10, "pairs", f, ProgressStyle::kSilent);
    bar.advance(10);
  }
  EXPECT_TRUE(contents(f).empty());
  std::fclose(f);
  EXPECT_EQ(ProgressBar::format_duration(65), "0:01:05");
  EXPECT_EQ(ProgressBar::format_duration(3 * 3600 + 7), "3:00:07");
  EXPECT_EQ(ProgressBar::format_duration(-1), "--:--");
}

// The trainer's use: a status after the ETA, a resumed start, a line every n counts in a log,
// a forced line that is not repeated, and messages between the lines.
TEST(ProgressBar, StatusTextFollowsTheEtaOnProgressLinesOnly) {
  FILE* f = std::tmpfile();
  {
    ProgressBar bar("train", 40, "img", f, ProgressStyle::kLog);
    bar.set_log_every(10);
    bar.set_status("epoch 1/2 step 1/5  total 0.25");
    bar.advance(8);
    bar.advance(8);  // crosses 10
  }
  const std::string text = contents(f);
  std::fclose(f);
  const size_t first_newline = text.find('\n');
  ASSERT_NE(first_newline, std::string::npos) << text;
  const std::string line = text.substr(0, first_newline);
  EXPECT_EQ(line.find("train [########............] 16/40 40%"), 0u) << line;
  EXPECT_NE(line.find("img/s  ETA "), std::string::npos) << line;
  EXPECT_TRUE(line.ends_with("  epoch 1/2 step 1/5  total 0.25")) << line;
  EXPECT_LT(line.find(" ETA "), line.find("epoch")) << line;
  const std::string final_line = text.substr(first_newline + 1);
  EXPECT_EQ(final_line.find("train: 16 img in 0:00:0"), 0u) << final_line;
  EXPECT_EQ(final_line.find("epoch"), std::string::npos) << final_line;
}

TEST(ProgressBar, LogEveryPrintsALineEachTimeTheCountCrossesAMultiple) {
  FILE* f = std::tmpfile();
  {
    ProgressBar bar("train", 100, "img", f, ProgressStyle::kLog);
    bar.set_log_every(8);
    for (int i = 0; i < 24; ++i) bar.advance(4);  // 4, 8, ..., 96: 12 multiples of 8
    EXPECT_EQ(bar.lines_printed(), 12);
    bar.show();  // 96 is already on the last line
    EXPECT_EQ(bar.lines_printed(), 12);
  }
  const std::string text = contents(f);
  std::fclose(f);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 13) << text;
  EXPECT_NE(text.find("] 8/100 8%"), std::string::npos) << text;
  EXPECT_NE(text.find("] 96/100 96%"), std::string::npos) << text;
  EXPECT_EQ(text.find("] 4/100"), std::string::npos) << text;
}

TEST(ProgressBar, StartAtCountsTowardsTheBarNotTowardsTheRate) {
  FILE* f = std::tmpfile();
  {
    ProgressBar bar("train", 1000, "img", f, ProgressStyle::kLog);
    bar.start_at(600);
    EXPECT_EQ(bar.done(), 600);
    bar.advance(100);
    bar.show();
    EXPECT_EQ(bar.lines_printed(), 1);
  }
  const std::string text = contents(f);
  std::fclose(f);
  EXPECT_NE(text.find("[##############......] 700/1000 70%"), std::string::npos) << text;
  EXPECT_NE(text.find("train: 100 img in"), std::string::npos) << text;  // this process's work
}

TEST(ProgressBar, AMessageOnATerminalKeepsTheBarLineAndStartsANewOne) {
  FILE* f = std::tmpfile();
  {
    ProgressBar bar("train", 10, "img", f, ProgressStyle::kTerminal);
    bar.advance(5);
    bar.show();
    bar.message("epoch 1 done");
    bar.message("a second one");
  }
  const std::string text = contents(f);
  std::fclose(f);
  const size_t message = text.find("epoch 1 done\n");
  ASSERT_NE(message, std::string::npos) << text;
  EXPECT_EQ(text.substr(message - 4, 4), "\x1b[K\n") << text;  // the bar line, ended
  EXPECT_NE(text.find("epoch 1 done\na second one\n\r"), std::string::npos) << text;
  EXPECT_NE(text.find("5/10 50%"), std::string::npos) << text;
}

}  // namespace
}  // namespace transteleop
