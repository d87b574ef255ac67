#pragma once
// A request to stop a run early (SIGINT, SIGTERM): the iterations look at it once per
// iteration, stop at that safe point and say so in the result; ray tracing (the
// first-collision source, beams, gathers, cameras) stops tracing at once, and the solve
// that follows reports the interruption. Here, below every folder that checks it. A signal handler
// can do no more than set a flag, so this one flag is process-wide.

#include <atomic>

namespace ordinate {

inline std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}
inline void request_stop() { stop_flag().store(true, std::memory_order_relaxed); }
inline bool stop_requested() { return stop_flag().load(std::memory_order_relaxed); }

}  // namespace ordinate
