// transteleop infer --model model.ttm --input PNG_OR_DIR [--threads N] [--json] [--save-input DIR]
//                   [--profile]:
// joint angles for 16-bit depth frames (mm), cropped as on the robot, on the runtime engine.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "render/depth_png.h"
#include "render/hand_crop.h"
#include "runtime/engine.h"
#include "runtime/hand_command.h"
#include "runtime/model_file.h"
#include "runtime/stage_stats.h"

namespace transteleop {

namespace {

namespace fs = std::filesystem;

std::vector<std::string> input_frames(const std::string& input) {
  if (!fs::exists(input)) throw Error(str("--input '", input, "' does not exist"));
  if (!fs::is_directory(input)) return {input};
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(input))
    if (e.is_regular_file() && e.path().extension() == ".png") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw Error(str("--input '", input, "' holds no .png frame"));
  return files;
}

}  // namespace

int run_infer_command(int argc, char** argv) {
  ArgParser p("transteleop infer",
              "Joint angles for 16-bit depth PNG frames (mm) on an exported model: each frame is\n"
              "cropped with the model's crop options (render/hand_crop.h, as on the robot) and run\n"
              "on the runtime engine; the network's latency of each frame is printed with it.");
  p.option("model", "MODEL.ttm", "the exported model (transteleop export)");
  p.option("input", "PNG_OR_DIR", "a depth PNG or a directory of them (sorted by name)");
  p.option("threads", "N", "engine threads", "1");
  p.flag("json", "one JSON object a line: {\"input\", \"joints_rad\": {name: rad}, \"latency_ms\"}");
  p.flag("profile", "after the frames, each layer's mean time per frame and the kernel that ran it");
  p.option("save-input", "DIR", "write each frame's network input there (S x S float32 LE, raw, "
           "<frame name>.f32)");
  p.epilog("Example:\n  transteleop infer --model out/demo/model.ttm --input out/demo/frames --json\n");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("model")) throw Error("--model MODEL.ttm is required");
  if (!p.has("input")) throw Error("--input PNG_OR_DIR is required");
  const std::vector<std::string> frames = input_frames(p.get("input"));
  InferenceEngine engine(read_model_file(p.get("model")), {.threads = p.get_int("threads"), .profile = p.flag_set("profile")});
  const InferenceModel& m = engine.model();
  const bool json = p.flag_set("json");
  const std::string save = p.get("save-input");
  if (!save.empty()) fs::create_directories(save);
  std::FILE* info = json ? stderr : stdout;
  std::fprintf(info, "model %s: %s, %d joints, input %dx%d, %s, %d thread(s)\n", p.get("model").c_str(),
               m.info.model_kind.c_str(), m.joints(), m.image_size(), m.image_size(),
               engine.precision_description().c_str(), engine.threads());

  CropResult crop;
  CropScratch scratch;
  std::vector<float> joints(size_t(m.joints()));
  std::vector<double> latencies;
  int failed = 0;
  for (const std::string& path : frames) {
    const cv::Mat depth = read_depth_png_u16(path);
    crop_hand(depth, {0, 0}, m.info.crop, &crop, &scratch);
    if (!crop.found) {
      ++failed;
      if (json) {
        std::printf("{\"input\": ");
        put_json_string(stdout, path);
        std::printf(", \"error\": ");
        put_json_string(stdout, "no hand: " + crop.failure);
        std::printf("}\n");
      }
      else
        std::printf("%s: no hand: %s\n", path.c_str(), crop.failure.c_str());
      continue;
    }
    const cv::Mat1f input = crop.image.isContinuous() ? crop.image : crop.image.clone();
    if (!save.empty()) {
      const std::string out = (fs::path(save) / (fs::path(path).stem().string() + ".f32")).string();
      std::ofstream f(out, std::ios::binary | std::ios::trunc);
      f.write(reinterpret_cast<const char*>(input.ptr<float>(0)), std::streamsize(sizeof(float) * input.total()));
      if (!f) throw Error(str("--save-input: cannot write '", out, "'"));
    }
    const auto t0 = std::chrono::steady_clock::now();
    engine.run(input.ptr<float>(0), joints.data());
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    latencies.push_back(ms);
    if (json) {
      std::printf("{\"input\": ");
      put_json_string(stdout, path);
      std::printf(", \"joints_rad\": {");
      for (int j = 0; j < m.joints(); ++j) {
        if (j) std::printf(", ");
        put_json_string(stdout, m.info.joint_names[size_t(j)]);
        std::printf(": %.6f", joints[size_t(j)]);
      }
      std::printf("}, \"latency_ms\": %.3f}\n", ms);
    } else {
      std::printf("%s  (%.2f ms)\n ", path.c_str(), ms);
      for (int j = 0; j < m.joints(); ++j)
        std::printf(" %s=%.3f", m.info.joint_names[size_t(j)].c_str(), joints[size_t(j)]);
      std::printf("\n");
    }
    std::fflush(stdout);
  }
  std::fprintf(info, "%zu frame(s), %d without a hand; network latency median %.2f ms, p99 %.2f ms\n",
               frames.size(), failed, percentile(latencies, 50), percentile(latencies, 99));
  const std::vector<LayerTiming> timings = engine.layer_timings();
  if (!timings.empty()) {
    double total = 0;
    for (const LayerTiming& t : timings) total += t.mean_ms;
    std::fprintf(info, "per layer, mean ms a frame (%.2f ms in all):\n", total);
    for (const LayerTiming& t : timings)
      std::fprintf(info, "  %-18s %8.3f  %5.1f%%  %s\n", t.name.c_str(), t.mean_ms, 100 * t.mean_ms / total,
                   t.kernel.c_str());
  }
  return failed == int(frames.size()) ? 1 : 0;
}

}  // namespace transteleop
