#include "core/progress.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace transteleop
