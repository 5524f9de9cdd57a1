#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <string>

#include <nlohmann/json.hpp>

#include "tools/commands.hpp"

namespace vgrade::cli {

namespace {
volatile std::sig_atomic_t g_interrupted = 0;

extern "C" void on_interrupt(int sig) {
  g_interrupted = 1;
  std::signal(sig, SIG_DFL);  // a second Ctrl-C ends the process at once
}
}  // namespace

void cancel_on_interrupt() {
  // Only Ctrl-C: SIGTERM (timeout, a batch scheduler) must end the process even where no
  // progress step is reached (a mesh reader's loop); outputs are atomic either way.
  std::signal(SIGINT, on_interrupt);
}

ProgressFn terminal_progress(bool force) {
  if (!force && !::isatty(STDERR_FILENO))
    return [](std::string_view, double) { return g_interrupted == 0; };
  struct State {
    std::mutex mutex;
    std::string stage;
    int percent = -1;
    std::chrono::steady_clock::time_point last{};
  };
  auto state = std::make_shared<State>();
  return [state](std::string_view stage, double fraction) {
    const int percent = static_cast<int>(fraction * 100.0 + 0.5);
    std::lock_guard<std::mutex> lock(state->mutex);
    const auto now = std::chrono::steady_clock::now();
    const bool changed_stage = stage != state->stage;
    if (g_interrupted) return false;
    if (!changed_stage && percent == state->percent) return true;
    if (!changed_stage && percent < 100 && now - state->last < std::chrono::milliseconds(100))
      return true;
    if (changed_stage && !state->stage.empty()) std::fputc('\n', stderr);
    state->stage = std::string(stage);
    state->percent = percent;
    state->last = now;
    std::fprintf(stderr, "\r%-24s %3d%%", state->stage.c_str(), percent);
    if (percent >= 100) {
      std::fputc('\n', stderr);
      state->stage.clear();
    }
    std::fflush(stderr);
    return true;
  };
}

std::string as_typed(const InputError& e) {
  const char* flag = nullptr;
  switch (e.param()) {
    case Param::LayerHeight: flag = "--layer-height"; break;
    case Param::FirstLayerHeight: flag = "--first-layer-height"; break;
    case Param::SlicingDirection: flag = "--direction"; break;
    case Param::CloseGap: flag = "--close-gap"; break;
    case Param::Dialect: flag = "--syntax"; break;
    case Param::SliceResolution: flag = "--resolution"; break;
    case Param::VoxelSize:
    case Param::PartVoxelSize:
    case Param::None: break;
  }
  if (!flag || !e.source().empty()) return e.what();
  return InputError("", flag, e.message()).what();
}

void warn(const std::string& message) {
  std::fprintf(stderr, "vgrade: warning: %s\n", message.c_str());
}

void print_json(const std::string& dumped) {
  std::fputs(dumped.c_str(), stdout);
  std::fputc('\n', stdout);
}

void print_json_error(const InputError& e, const std::string& text) {
  nlohmann::ordered_json j;
  j["ok"] = false;
  j["error"] = {{"file", e.source()}, {"field", e.field()}, {"message", e.message()},
                {"text", text}};
  print_json(j.dump());
}

}  // namespace vgrade::cli
