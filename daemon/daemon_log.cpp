// daemon_log.cpp — see daemon_log.hpp for the design note.
#include "daemon/daemon_log.hpp"

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <vector>

#include <spdlog/async.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/rotating_file_sink.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

namespace dl::daemon {
namespace {

// %j: the message as a JSON string (quotes and escapes included).
class JsonMessage final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    const std::string s = nlohmann::json(std::string(msg.payload.data(), msg.payload.size()))
                              .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    dest.append(s.data(), s.data() + s.size());
  }
  [[nodiscard]] std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JsonMessage>();
  }
};

constexpr std::size_t queue_lines = 8192;

}  // namespace

void setup_log(const LogSettings& settings, const std::string& json_path, bool to_stderr) {
  if (!spdlog::thread_pool()) spdlog::init_thread_pool(queue_lines, 1);
  std::vector<spdlog::sink_ptr> sinks;
  const char* journal = std::getenv("JOURNAL_STREAM");
  if (to_stderr && journal != nullptr && *journal != '\0') {
    sinks.push_back(std::make_shared<spdlog::sinks::systemd_sink_mt>("drivelined"));
    sinks.back()->set_pattern("%v");
  } else if (to_stderr) {
    sinks.push_back(std::make_shared<spdlog::sinks::stderr_sink_mt>());
    sinks.back()->set_pattern("%Y-%m-%d %H:%M:%S.%e %-5l %v");
  }
  if (!json_path.empty()) {
    auto file =
        std::make_shared<spdlog::sinks::rotating_file_sink_mt>(json_path, settings.json_max_bytes, settings.json_files);
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<JsonMessage>('j').set_pattern(R"({"t":"%Y-%m-%dT%H:%M:%S.%f%z","level":"%l","msg":%j})");
    file->set_formatter(std::move(formatter));
    sinks.push_back(std::move(file));
  }
  auto logger = std::make_shared<spdlog::async_logger>("drivelined", sinks.begin(), sinks.end(), spdlog::thread_pool(),
                                                       spdlog::async_overflow_policy::overrun_oldest);
  logger->set_level(spdlog::level::from_str(settings.level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(std::move(logger));
}

std::uint64_t dropped_lines() noexcept {
  const auto pool = spdlog::thread_pool();
  return pool ? static_cast<std::uint64_t>(pool->overrun_counter()) : 0;
}

void flush_log() noexcept {
  try {
    spdlog::default_logger()->flush();
  } catch (...) {  // nothing more can be said about a log that cannot be written
  }
}

void WarningLimiter::configure(double per_min) noexcept {
  per_s_ = per_min / 60.0;
  burst_ = std::max(1.0, per_min);
  started_.fill(false);
}

bool WarningLimiter::allow(std::size_t kind, double now_s) noexcept {
  kind = std::min(kind, kinds - 1);
  if (!started_[kind]) {
    started_[kind] = true;
    tokens_[kind] = burst_;
    last_s_[kind] = now_s;
  }
  tokens_[kind] = std::min(burst_, tokens_[kind] + (now_s - last_s_[kind]) * per_s_);
  last_s_[kind] = now_s;
  if (tokens_[kind] >= 1.0) {
    tokens_[kind] -= 1.0;
    return true;
  }
  ++suppressed_[kind];
  return false;
}

std::uint64_t WarningLimiter::take_suppressed(std::size_t kind) noexcept {
  kind = std::min(kind, kinds - 1);
  return std::exchange(suppressed_[kind], 0);
}

}  // namespace dl::daemon
