// `transteleop dataset ...` as a user runs it: the built binary, its exit codes and its output.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "dataset/shard_runner.h"
#include "tests/dataset/bighand_layout.h"
#include "tests/dataset/test_pairs.h"

namespace transteleop {
namespace {

namespace fs = std::filesystem;

struct CliRun {
  int exit_code = -1;
  std::string out, err;
};

// Runs the CLI with stdout and stderr to files (so stderr is not a terminal: log-style progress).
CliRun run_cli(const std::string& args, const std::string& dir) {
  const std::string out = dir + "/stdout.txt", err = dir + "/stderr.txt";
  const std::string command = std::string(TT_CLI_BINARY) + " " + args + " > " + out + " 2> " + err;
  const int status = std::system(command.c_str());
  CliRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = testing::read_bytes(out);
  run.err = testing::read_bytes(err);
  return run;
}

std::string tiny_config(const std::string& dir) {
  const std::string path = dir + "/tiny.yaml";
  std::ofstream(path) << "seed: 3\nnum_shards: 3\nsamples_per_shard: 5\n"
                         "split: {ranges: {train: [0, 1], val: [1, 2], test: [2, 3]}}\n"
                         "robot: {mapping: " TT_SOURCE_DIR "/configs/robots/shadow_e_right.yaml}\n";
  return path;
}

TEST(DatasetCli, HelpListsTheSubcommandsAndOptions) {
  const std::string dir = testing::fresh_test_dir("cli_help");
  CliRun run = run_cli("dataset --help", dir);
  EXPECT_EQ(run.exit_code, 0);
  for (const char* word : {"generate", "inspect", "import-bighand"}) EXPECT_NE(run.out.find(word), std::string::npos) << word;
  run = run_cli("dataset generate --help", dir);
  EXPECT_EQ(run.exit_code, 0);
  for (const char* word : {"--config", "--out", "--shards", "--threads"}) EXPECT_NE(run.out.find(word), std::string::npos) << word;
  run = run_cli("dataset inspect --help", dir);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_NE(run.out.find("--sheet"), std::string::npos);
  run = run_cli("dataset import-bighand --help", dir);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_NE(run.out.find("--labels"), std::string::npos);
  run = run_cli("dataset genrate", dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("did you mean 'generate'"), std::string::npos) << run.err;
  run = run_cli("dataset generate --config x.yaml --out d --thread 2", dir);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("--threads"), std::string::npos) << run.err;
  run = run_cli("--help", dir);
  EXPECT_NE(run.out.find("dataset"), std::string::npos);
}

TEST(DatasetCli, GenerateInspectAndDetectDamage) {
  const std::string dir = testing::fresh_test_dir("cli_generate");
  const std::string config = tiny_config(dir);
  const std::string out = dir + "/data";
  // Two nodes' worth: shards 0:2 then the rest.
  CliRun run = run_cli("dataset generate --config " + config + " --out " + out + " --shards 0:2 --threads 2", dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("2 shard(s) written"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("retarget"), std::string::npos) << run.out;  // the stage split
  // Not a terminal: a handful of log lines, no carriage-return redraws.
  EXPECT_EQ(run.err.find('\r'), std::string::npos);
  EXPECT_LE(std::count(run.err.begin(), run.err.end(), '\n'), 15) << run.err;
  run = run_cli("dataset generate --config " + config + " --out " + out + " --threads 1", dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("1 shard(s) written, 2 already complete"), std::string::npos) << run.out;

  const std::string sheet = dir + "/sheet.png";
  run = run_cli("dataset inspect " + out + " --sheet " + sheet + " --samples 4", dir);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("15 sample(s) verified"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("0 problem(s)"), std::string::npos) << run.out;
  for (const char* word : {"train", "val", "test", "FFJ3", "THJ5", "rejected"})
    EXPECT_NE(run.out.find(word), std::string::npos) << word;
  const cv::Mat image = cv::imread(sheet, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_GT(image.cols, 3 * 192);  // three tiles a row
  EXPECT_GT(image.rows, 4 * 192);  // four pairs

  // Damage one chunk of the val shard: inspect names the shard and the sample, exits 1.
  const std::string val = shard_file_path(out, "val", 1);
  {
    const hid_t file = H5Fopen(val.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(file, "robot_crop", H5P_DEFAULT);
    hsize_t offset[3] = {2, 0, 0};
    unsigned mask = 0;
    haddr_t address = 0;
    hsize_t size = 0;
    ASSERT_GE(H5Dget_chunk_info_by_coord(d, offset, &mask, &address, &size), 0);
    H5Dclose(d);
    H5Fclose(file);
    std::fstream f(val, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(address + size / 2));
    f.put('\x42');
  }
  run = run_cli("dataset inspect " + out, dir);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.out.find("1 problem(s)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find(val), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("sample 2"), std::string::npos) << run.out;
}

TEST(DatasetCli, ConfigErrorsAreReportedWithTheFile) {
  const std::string dir = testing::fresh_test_dir("cli_config_error");
  const std::string bad = dir + "/bad.yaml";
  std::ofstream(bad) << "num_shards: 2\nsamples_per_shard: 1\nsplit: {fractions: {train: 1}}\n"
                        "robot: {mapping: x.yaml}\nsede: 3\n";
  const CliRun run = run_cli("dataset generate --config " + bad + " --out " + dir + "/o", dir);
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("bad.yaml"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("unknown key 'sede'"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("seed"), std::string::npos) << run.err;
}

TEST(DatasetCli, ImportBigHandLayout) {
  const std::string dir = testing::fresh_test_dir("cli_bighand");
  const testing::BigHandLayout layout = testing::make_bighand_layout(dir, 2);
  const std::string config = dir + "/import.yaml";
  std::ofstream(config) << testing::bighand_import_config_text(10, "{fractions: {train: 1}}");
  CliRun run = run_cli("dataset import-bighand --labels " + layout.labels + " --depth-dir " +
                        layout.depth_dir + " --config " + config + " --out " + dir + "/data --threads 2",
                    dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("2 pairs"), std::string::npos) << run.out;
  run = run_cli("dataset inspect " + dir + "/data", dir);
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("recording"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("2 sample(s) verified"), std::string::npos) << run.out;
}

}  // namespace
}  // namespace transteleop
