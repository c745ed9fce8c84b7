#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "dataset/shard_format.h"
#include "dataset/shard_reader.h"
#include "dataset/shard_writer.h"
#include "tests/core/error_text.h"
#include "tests/dataset/test_pairs.h"

namespace transteleop {
namespace {

namespace fs = std::filesystem;
using testing::error_of;

ShardInfo test_info(int64_t index = 3) {
  ShardInfo info;
  info.generator_config = "seed: 7\nnum_shards: 10\n";
  info.source_revision = "test-revision";
  info.shard_index = index;
  info.num_shards = 10;
  info.split = "val";
  info.origin = "synthetic";
  info.capacity = 150;
  return info;
}

// Writes pairs test_pair(first .. first + n - 1) into `path`.
void write_shard(const std::string& path, uint64_t first, int n, const ShardWriteOptions& options = {}) {
  ShardWriter writer(path, test_info(), options);
  for (int i = 0; i < n; ++i) writer.append(testing::test_pair(first + uint64_t(i)));
  RejectCounts rejected;
  rejected.retarget = 5;
  rejected.human_crop = 2;
  writer.finish(rejected);
}

void expect_same_pair(const Pair& a, const Pair& b) {
  EXPECT_EQ(cv::countNonZero(a.human_crop != b.human_crop), 0);
  EXPECT_EQ(cv::countNonZero(a.robot_crop != b.robot_crop), 0);
  EXPECT_EQ(a.joints_rad, b.joints_rad);
  for (int k = 0; k < kPairNumRobotKeypoints; ++k) EXPECT_EQ(a.robot_keypoints_px[k], b.robot_keypoints_px[k]);
  for (int k = 0; k < kPairNumHumanKeypoints; ++k)
    EXPECT_EQ(a.human_keypoints_camera_m[k], b.human_keypoints_camera_m[k]);
  EXPECT_EQ(a.hand_angles_rad, b.hand_angles_rad);
  EXPECT_EQ(a.hand_scale, b.hand_scale);
  EXPECT_EQ(a.T_world_wrist.matrix(), b.T_world_wrist.matrix());
  EXPECT_EQ(a.T_world_human_camera.matrix(), b.T_world_human_camera.matrix());
  EXPECT_EQ(a.T_world_robot_camera.matrix(), b.T_world_robot_camera.matrix());
  EXPECT_EQ(a.retarget_tip_error_m, b.retarget_tip_error_m);
  EXPECT_EQ(a.retarget_cost, b.retarget_cost);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.attempts, b.attempts);
  EXPECT_EQ(a.origin, b.origin);
  EXPECT_EQ(a.frame_name, b.frame_name);
}

TEST(ShardFormat, Crc32MatchesTheStandardCheckValue) {
  // The CRC-32/ISO-HDLC check value (the CRC of "123456789"), as zlib and PNG compute it.
  const std::string text = "123456789";
  EXPECT_EQ(crc32_update(0, reinterpret_cast<const uint8_t*>(text.data()), text.size()), 0xCBF43926u);
  const uint32_t part = crc32_update(0, reinterpret_cast<const uint8_t*>(text.data()), 4);
  EXPECT_EQ(crc32_update(part, reinterpret_cast<const uint8_t*>(text.data()) + 4, 5), 0xCBF43926u);
}

TEST(ShardFormat, Crc32MatchesTheBitwiseDefinitionForEveryLengthAndAlignment) {
  std::vector<uint8_t> bytes(300);
  for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = uint8_t(testing::test_mix(i));
  auto bitwise = [](const uint8_t* data, size_t n) {
    uint32_t crc = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
      crc ^= data[i];
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
  };
  for (size_t offset = 0; offset < 9; ++offset)
    for (size_t n = 0; n + offset <= bytes.size(); n += 7)
      ASSERT_EQ(crc32_update(0, bytes.data() + offset, n), bitwise(bytes.data() + offset, n))
          << "offset " << offset << " length " << n;
}

TEST(ShardFormat, ChecksumCoversEveryField) {
  const Pair base = testing::test_pair(11);
  const uint32_t crc = sample_checksum(base);
  const auto fields = shard_fields();
  std::vector<uint8_t> packed;
  pack_sample(base, &packed);
  ASSERT_EQ(packed.size(), packed_sample_bytes());
  // Changing one byte of any field's packed bytes changes the checksum, and unpacking the
  // packed bytes gives the pair back.
  size_t offset = 0;
  for (const ShardField& f : fields) {
    std::vector<uint8_t> changed = packed;
    changed[offset + f.bytes() / 2] ^= 0x10;
    EXPECT_NE(crc32_update(0, changed.data(), changed.size()), crc) << f.name;
    offset += f.bytes();
  }
  Pair back = make_empty_pair();
  offset = 0;
  for (const ShardField& f : fields) {
    f.unpack(packed.data() + offset, &back);
    offset += f.bytes();
  }
  expect_same_pair(base, back);
}

TEST(Shard, WriteThenReadGivesEveryFieldBack) {
  const std::string dir = testing::fresh_test_dir("shard_roundtrip");
  const std::string path = dir + "/shard.h5";
  write_shard(path, 100, 150);  // 150 = two full batches of 64 and a partial one
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(partial_shard_path(path)));

  ShardReader reader(path);
  EXPECT_EQ(reader.size(), 150);
  const ShardInfo& info = reader.info();
  EXPECT_EQ(info.schema_version, kShardSchemaVersion);
  EXPECT_EQ(info.generator_config, test_info().generator_config);
  EXPECT_EQ(info.source_revision, "test-revision");
  EXPECT_EQ(info.shard_index, 3);
  EXPECT_EQ(info.num_shards, 10);
  EXPECT_EQ(info.split, "val");
  EXPECT_EQ(info.origin, "synthetic");
  EXPECT_EQ(info.capacity, 150);
  EXPECT_EQ(info.count, 150);
  EXPECT_EQ(info.rejected.retarget, 5);
  EXPECT_EQ(info.rejected.human_crop, 2);
  EXPECT_EQ(info.rejected.robot_crop, 0);
  EXPECT_TRUE(info.complete);
  // Out of order, across block boundaries.
  for (int64_t i : {0, 149, 63, 64, 128, 7, 100}) {
    SCOPED_TRACE(i);
    expect_same_pair(reader.read(i), testing::test_pair(100 + uint64_t(i)));
  }
  const auto cheap = read_shard_info(path);
  ASSERT_TRUE(cheap.has_value());
  EXPECT_EQ(cheap->count, 150);
}

TEST(Shard, EmptyShardIsValid) {
  const std::string path = testing::fresh_test_dir("shard_empty") + "/empty.h5";
  write_shard(path, 0, 0);
  ShardReader reader(path);
  EXPECT_EQ(reader.size(), 0);
}

TEST(Shard, SameSamplesGiveTheSameBytes) {
  const std::string dir = testing::fresh_test_dir("shard_bytes");
  write_shard(dir + "/a.h5", 5, 70);
  write_shard(dir + "/b.h5", 5, 70);
  const std::string a = testing::read_bytes(dir + "/a.h5"), b = testing::read_bytes(dir + "/b.h5");
  ASSERT_GT(a.size(), 10000u);
  EXPECT_TRUE(a == b) << "two writes of the same samples differ (timestamps or uninitialized bytes?)";
  write_shard(dir + "/c.h5", 6, 70);
  EXPECT_FALSE(a == testing::read_bytes(dir + "/c.h5"));
}

TEST(Shard, DeflateCompressesBackgroundHeavyCrops) {
  const std::string dir = testing::fresh_test_dir("shard_deflate");
  write_shard(dir + "/raw.h5", 1, 64, ShardWriteOptions{0});
  write_shard(dir + "/z.h5", 1, 64, ShardWriteOptions{4});
  const auto raw = fs::file_size(dir + "/raw.h5"), z = fs::file_size(dir + "/z.h5");
  EXPECT_GT(raw, 64u * 2 * 96 * 96 * 4);  // shuffle alone does not shrink
  EXPECT_LT(z, raw / 2);
  ShardReader reader(dir + "/z.h5");
  expect_same_pair(reader.read(40), testing::test_pair(41));
}

TEST(Shard, UnfinishedWriterLeavesNoFile) {
  const std::string dir = testing::fresh_test_dir("shard_unfinished");
  const std::string path = dir + "/shard.h5";
  {
    ShardWriter writer(path, test_info());
    for (int i = 0; i < 80; ++i) writer.append(testing::test_pair(uint64_t(i)));
    EXPECT_TRUE(fs::exists(partial_shard_path(path)));
    EXPECT_FALSE(fs::exists(path));
  }  // destroyed without finish(): an exception or a stop
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(partial_shard_path(path)));
}

TEST(Shard, MissingDirectoryIsAnError) {
  const std::string msg = error_of([] { ShardWriter w("/nonexistent_dir_tt/shard.h5", test_info()); });
  EXPECT_NE(msg.find("/nonexistent_dir_tt/shard.h5.partial"), std::string::npos) << msg;
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
}

// Where the chunk holding `sample` of `dataset` lies in the file.
std::pair<haddr_t, hsize_t> chunk_location(const std::string& path, const char* dataset, hsize_t sample) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(file, dataset, H5P_DEFAULT);
  hsize_t offset[3] = {sample, 0, 0};
  unsigned filter_mask = 0;
  haddr_t address = 0;
  hsize_t size = 0;
  EXPECT_GE(H5Dget_chunk_info_by_coord(d, offset, &filter_mask, &address, &size), 0);
  H5Dclose(d);
  H5Fclose(file);
  return {address, size};
}

void flip_byte(const std::string& path, uint64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(std::streamoff(offset));
  char c = 0;
  f.read(&c, 1);
  c = char(c ^ 0x5A);
  f.seekp(std::streamoff(offset));
  f.write(&c, 1);
}

TEST(Shard, FlippedByteInAChunkNamesTheShardAndTheSample) {
  const std::string path = testing::fresh_test_dir("shard_flip") + "/shard-00003.h5";
  write_shard(path, 0, 20);
  const auto [address, size] = chunk_location(path, "human_crop", 12);  // one sample per chunk
  ASSERT_GT(size, 100u);
  flip_byte(path, address + size / 2);

  ShardReader reader(path);  // the attributes and other chunks are intact
  expect_same_pair(reader.read(11), testing::test_pair(11));
  const std::string msg = error_of([&] { reader.read(12); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("sample 12"), std::string::npos) << msg;
  EXPECT_NE(msg.find("human_crop"), std::string::npos) << msg;
  // The undamaged samples of the same block stay readable after the error.
  expect_same_pair(reader.read(13), testing::test_pair(13));
}

TEST(Shard, RewrittenValueFailsTheSampleChecksum) {
  // A change that HDF5's own Fletcher32 cannot see (the value is rewritten through HDF5, which
  // recomputes the chunk checksum), e.g. a buggy tool editing the file: the per-sample CRC-32 sees it.
  const std::string path = testing::fresh_test_dir("shard_crc") + "/shard.h5";
  write_shard(path, 0, 10);
  {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t d = H5Dopen2(file, "joints_rad", H5P_DEFAULT);
    const hid_t space = H5Dget_space(d);
    hsize_t start[2] = {7, 3}, count[2] = {1, 1};
    H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t memory = H5Screate_simple(2, count, nullptr);
    const float value = 0.123f;
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_FLOAT, memory, space, H5P_DEFAULT, &value), 0);
    H5Sclose(memory);
    H5Sclose(space);
    H5Dclose(d);
    H5Fclose(file);
  }
  ShardReader reader(path);
  expect_same_pair(reader.read(6), testing::test_pair(6));
  const std::string msg = error_of([&] { reader.read(7); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("sample 7"), std::string::npos) << msg;
  EXPECT_NE(msg.find("CRC-32 mismatch"), std::string::npos) << msg;
}

TEST(Shard, TruncatedFileIsRejectedWithItsName) {
  const std::string path = testing::fresh_test_dir("shard_truncated") + "/shard-00001.h5";
  write_shard(path, 0, 20);
  fs::resize_file(path, fs::file_size(path) / 2);
  std::string why;
  EXPECT_FALSE(read_shard_info(path, &why).has_value());
  EXPECT_NE(why.find("truncated"), std::string::npos) << why;
  const std::string msg = error_of([&] { ShardReader reader(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
}

TEST(Shard, NotAShardIsRejected) {
  const std::string dir = testing::fresh_test_dir("shard_foreign");
  {
    std::ofstream(dir + "/text.h5") << "hello";
  }
  EXPECT_NE(error_of([&] { ShardReader r(dir + "/text.h5"); }).find("not a readable HDF5 file"),
            std::string::npos);
  const hid_t file = H5Fcreate((dir + "/other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(file);
  EXPECT_NE(error_of([&] { ShardReader r(dir + "/other.h5"); }).find("not a transteleop shard"),
            std::string::npos);
  EXPECT_NE(error_of([&] { ShardReader r(dir + "/missing.h5"); }).find("no such file"),
            std::string::npos);
}

// h5py (Debian: python3-h5py) reads a shard as docs/dataset.md shows.
TEST(Shard, ReadableWithH5py) {
  if (std::system("/usr/bin/python3 -c 'import h5py' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "python3-h5py is not installed";
  const std::string dir = testing::fresh_test_dir("shard_h5py");
  const std::string path = dir + "/shard.h5";
  write_shard(path, 40, 3);
  const Pair expected = testing::test_pair(41);
  std::string field_names;
  for (const ShardField& f : shard_fields()) field_names += str(field_names.empty() ? "" : ",", f.name);
  const std::string script = dir + "/read.py";
  {
    std::ofstream py(script);
    py << "import sys, zlib, h5py, numpy as np\n"
          "f = h5py.File(sys.argv[1], 'r')\n"
          "fields = sys.argv[2].split(',')\n"
          "for i in range(f.attrs['count']):\n"
          "    packed = b''.join(f[name][i:i + 1].tobytes() for name in fields)\n"
          "    assert zlib.crc32(packed) == f['crc32'][i], (i, zlib.crc32(packed), f['crc32'][i])\n"
          "a = f.attrs\n"
          "assert a['format'] == 'transteleop.pairs', a['format']\n"
          "assert a['split'] == 'val' and a['complete'] == 1 and a['count'] == 3\n"
          "assert list(a['joint_names'])[:2] == ['FFJ4', 'FFJ3'], a['joint_names']\n"
          "assert f['human_crop'].shape == (3, 96, 96) and f['human_crop'].dtype == np.float32\n"
          "assert f['robot_keypoints_px'].shape == (3, 15, 2)\n"
          "T = f['T_world_robot_camera'][1]\n"
          "print(repr(float(f['joints_rad'][1, 5])), repr(float(f['robot_keypoints_px'][1, 4, 1])),\n"
          "      repr(float(T[1, 3])), repr(float(f['human_crop'][1].sum(dtype=np.float64))),\n"
          "      int(f['seed'][1]), f['frame_name'][1].decode())\n";
  }
  const std::string out = dir + "/out.txt";
  ASSERT_EQ(std::system(("/usr/bin/python3 " + script + " " + path + " " + field_names + " > " + out).c_str()), 0);
  std::ifstream in(out);
  double joint = 0, keypoint_v = 0, camera_y = 0, crop_sum = 0;
  uint64_t seed = 0;
  std::string frame;
  in >> joint >> keypoint_v >> camera_y >> crop_sum >> seed >> frame;
  EXPECT_EQ(float(joint), expected.joints_rad[5]);
  EXPECT_EQ(float(keypoint_v), expected.robot_keypoints_px[4].y());
  EXPECT_EQ(camera_y, expected.T_world_robot_camera.translation().y());  // row-major 4x4
  EXPECT_NEAR(crop_sum, cv::sum(expected.human_crop)[0], 1e-6 * 9216);
  EXPECT_EQ(seed, expected.seed);
  EXPECT_EQ(frame, expected.frame_name);
}

}  // namespace
}  // namespace transteleop
