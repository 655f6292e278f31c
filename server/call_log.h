#pragma once
// The server's log: text lines for people, or one JSON object per line for a log collector
// (`--log-format json`). Every call ends in one record with its request id, method, peer, role, status
// code and latency; a failed call's status message is added, escaped and cut short, because messages quote
// what callers sent. Nothing a caller sends is logged whole.

#include <cstddef>
#include <string>
#include <string_view>

namespace tandem::server {

enum class LogFormat { kText, kJson };

// Parses "text" or "json".
bool ParseLogFormat(std::string_view name, LogFormat* format);

// Sets the process-wide format and level (spdlog's names: trace ... off) for every line, the servers' own
// and the call records. Call once, before the server starts.
void ConfigureLogging(LogFormat format, const std::string& level);

struct CallRecord {
  std::string request_id;
  std::string method;
  std::string peer;
  std::string role;
  std::string caller;  // the tokens file entry's name (AccessControl's Caller)
  std::string code;   // the canonical name, e.g. "OK", "INVALID_ARGUMENT"
  double latency_ms = 0;
  std::string message;  // the status message of a failed call; empty when OK
};

// One line: info for OK, warn otherwise.
void LogCall(const CallRecord& record);

// `text` as the inside of a JSON string: quotes, backslashes and control characters escaped, bytes that
// are not UTF-8 replaced by U+FFFD, at most `max_bytes` of `text` kept (then "...(N bytes)").
std::string JsonEscaped(std::string_view text, std::size_t max_bytes);

// The longest status message a call record keeps.
inline constexpr std::size_t kMaxLoggedMessage = 1000;

}  // namespace tandem::server
