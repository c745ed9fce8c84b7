// Every shipped render config (configs/render/*.yaml) is read by the reader `transteleop render
// --config` uses. (default.yaml against the built-in defaults: render_command_test.cc.)
#include <gtest/gtest.h>

#include "core/config_reader.h"
#include "core/error.h"
#include "render/render_config.h"
#include "tests/core/shipped_configs.h"

namespace transteleop {
namespace {

using testing::shipped_configs;

TEST(ShippedRenderConfigs, EveryOneReads) {
  for (const std::string& path : shipped_configs("render")) {
    SCOPED_TRACE(path);
    try {
      const RenderConfig c = read_render_config(ConfigReader::load(path));
      EXPECT_GT(c.forearm_camera.distance_m, 0.0);
      EXPECT_EQ(c.human_crop.output_size_px, 96);  // the network's input size
      EXPECT_EQ(c.robot_crop.output_size_px, 96);
    } catch (const Error& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

}  // namespace
}  // namespace transteleop
