// The hand command the pipeline sends at every tick, and where it goes: a CommandSink (the robot
// side: a ROS JointTrajectory publisher in the next issue; JSON lines on stdout; memory for
// tests). A sink is called from the pipeline's loop: it should not block or allocate per call.
#pragma once

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

namespace transteleop {

struct HandCommand {
  int64_t tick = 0;             // the pipeline's tick, from 0
  int64_t frame_id = -1;        // the frame the joints come from
  double capture_time_s = 0.0;  // that frame's capture time (pipeline clock)
  double send_time_s = 0.0;     // when the pipeline sends it
  // True when this repeats the last safe command because the tick's frame was missing, stale or
  // rejected (joints and frame_id are then the last good frame's).
  bool held = false;
  std::span<const std::string> joint_names{};  // (J), the network's order
  std::span<const double> joints_rad{};        // (J)
};

// Writes s as a JSON string: quoted, with quotes, backslashes and control characters escaped.
void put_json_string(std::FILE* out, const std::string& s);

class CommandSink {
 public:
  virtual ~CommandSink() = default;
  virtual void send(const HandCommand& command) = 0;
};

// One JSON object a line, flushed per line:
//   {"tick": 3, "frame_id": 9, "capture_time_s": 0.3, "send_time_s": 0.312, "held": false,
//    "joints_rad": {"rh_FFJ4": 0.0123, ...}}
class JsonLinesSink : public CommandSink {
 public:
  explicit JsonLinesSink(std::FILE* out = stdout) : out_(out) {}
  void send(const HandCommand& command) override;

 private:
  std::FILE* out_;
};

// Keeps every command (copied), for tests and for replaying what was sent.
class MemorySink : public CommandSink {
 public:
  struct Sent {
    int64_t tick = 0, frame_id = -1;
    double capture_time_s = 0.0, send_time_s = 0.0;
    bool held = false;
    std::vector<double> joints_rad{};
  };
  void send(const HandCommand& command) override;
  std::vector<Sent> sent;
};

}  // namespace transteleop
