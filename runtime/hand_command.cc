#include "runtime/hand_command.h"

namespace transteleop {

void put_json_string(std::FILE* out, const std::string& s) {
  std::fputc('"', out);
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      std::fputc('\\', out);
      std::fputc(c, out);
    } else if (c < 0x20) {
      std::fprintf(out, "\\u%04x", c);
    } else {
      std::fputc(c, out);
    }
  }
  std::fputc('"', out);
}

void JsonLinesSink::send(const HandCommand& c) {
  std::fprintf(out_,
               "{\"tick\": %lld, \"frame_id\": %lld, \"capture_time_s\": %.6f, "
               "\"send_time_s\": %.6f, \"held\": %s, \"joints_rad\": {",
               static_cast<long long>(c.tick), static_cast<long long>(c.frame_id), c.capture_time_s,
               c.send_time_s, c.held ? "true" : "false");
  for (size_t j = 0; j < c.joints_rad.size(); ++j) {
    if (j) std::fputs(", ", out_);
    put_json_string(out_, j < c.joint_names.size() ? c.joint_names[j] : std::string());
    std::fprintf(out_, ": %.9g", c.joints_rad[j]);
  }
  std::fputs("}}\n", out_);
  std::fflush(out_);
}

void MemorySink::send(const HandCommand& c) {
  sent.push_back(Sent{.tick = c.tick,
                      .frame_id = c.frame_id,
                      .capture_time_s = c.capture_time_s,
                      .send_time_s = c.send_time_s,
                      .held = c.held,
                      .joints_rad = std::vector<double>(c.joints_rad.begin(), c.joints_rad.end())});
}

}  // namespace transteleop
