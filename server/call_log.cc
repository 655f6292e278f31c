#include "server/call_log.h"

#include <google/protobuf/stubs/logging.h>
#include <grpc/support/log.h>

#include <spdlog/formatter.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::server {
namespace {

// The call records' logger: in JSON its payload is already the record's fields, so the formatter must
// tell its lines from the others'.
constexpr char kCallLoggerName[] = "call";

// A longer line of the server's own is cut: what it quotes may have come from a caller.
constexpr std::size_t kMaxLoggedLine = 4000;

LogFormat& ConfiguredFormat() {
  static LogFormat format = LogFormat::kText;
  return format;
}

std::shared_ptr<spdlog::logger>& CallLogger() {
  static std::shared_ptr<spdlog::logger> logger;
  return logger;
}

// The length of the UTF-8 sequence at text[i], or 0 when the bytes there are not one.
std::size_t Utf8SequenceLength(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char lead = byte(i);
  std::size_t length = 0;
  unsigned int min_code_point = 0;
  if (lead >= 0xc2 && lead <= 0xdf) {
    length = 2, min_code_point = 0x80;
  } else if (lead >= 0xe0 && lead <= 0xef) {
    length = 3, min_code_point = 0x800;
  } else if (lead >= 0xf0 && lead <= 0xf4) {
    length = 4, min_code_point = 0x10000;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  unsigned int code_point = lead & (0x7f >> length);
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(i + k) & 0xc0) != 0x80) return 0;
    code_point = (code_point << 6) | (byte(i + k) & 0x3f);
  }
  const bool surrogate = code_point >= 0xd800 && code_point <= 0xdfff;
  if (code_point < min_code_point || code_point > 0x10ffff || surrogate) return 0;
  return length;
}

std::string Iso8601Utc(std::chrono::system_clock::time_point time) {
  const std::time_t seconds = std::chrono::system_clock::to_time_t(time);
  const auto millis =
      std::chrono::duration_cast<std::chrono::milliseconds>(time.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char text[40];
  const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  char with_millis[48];
  std::snprintf(with_millis, sizeof with_millis, "%.*s.%03dZ", static_cast<int>(n), text, static_cast<int>(millis));
  return with_millis;
}

class JsonLineFormatter final : public spdlog::formatter {
 public:
  void format(const spdlog::details::log_msg& message, spdlog::memory_buf_t& dest) override {
    const auto level = spdlog::level::to_string_view(message.level);
    std::string line = StrCat("{\"time\":\"", Iso8601Utc(message.time), "\",\"level\":\"",
                              std::string_view(level.data(), level.size()), "\"");
    const std::string_view payload(message.payload.data(), message.payload.size());
    if (std::string_view(message.logger_name.data(), message.logger_name.size()) == kCallLoggerName) {
      line += ',';
      line += payload;
    } else {
      line += ",\"message\":\"";
      line += JsonEscaped(payload, kMaxLoggedLine);
      line += '"';
    }
    line += "}\n";
    dest.append(line.data(), line.data() + line.size());
  }
  std::unique_ptr<spdlog::formatter> clone() const override { return std::make_unique<JsonLineFormatter>(); }
};

std::string JsonField(std::string_view name, std::string_view value) {
  return StrCat("\"", name, "\":\"", JsonEscaped(value, kMaxLoggedMessage), "\"");
}

}  // namespace

bool ParseLogFormat(std::string_view name, LogFormat* format) {
  if (name == "text") {
    *format = LogFormat::kText;
  } else if (name == "json") {
    *format = LogFormat::kJson;
  } else {
    return false;
  }
  return true;
}

namespace {

// gRPC's and libprotobuf's own messages (a TLS handshake that failed, a request with invalid UTF-8) go
// through our logger, so that a JSON log holds nothing but JSON lines.
void LogFromGrpc(gpr_log_func_args* args) {
  const spdlog::level::level_enum level = args->severity == GPR_LOG_SEVERITY_ERROR ? spdlog::level::err
                                          : args->severity == GPR_LOG_SEVERITY_INFO ? spdlog::level::info
                                                                                    : spdlog::level::debug;
  spdlog::log(level, "grpc: {} ({}:{})", args->message ? args->message : "", args->file ? args->file : "", args->line);
}

void LogFromProtobuf(google::protobuf::LogLevel severity, const char* file, int line, const std::string& message) {
  const spdlog::level::level_enum level = severity >= google::protobuf::LOGLEVEL_ERROR     ? spdlog::level::err
                                          : severity == google::protobuf::LOGLEVEL_WARNING ? spdlog::level::warn
                                                                                           : spdlog::level::info;
  spdlog::log(level, "protobuf: {} ({}:{})", message, file ? file : "", line);
}

}  // namespace

void ConfigureLogging(LogFormat format, const std::string& level) {
  gpr_set_log_function(LogFromGrpc);
  google::protobuf::SetLogHandler(LogFromProtobuf);
  if (!CallLogger()) {
    CallLogger() = spdlog::default_logger()->clone(kCallLoggerName);
    spdlog::register_logger(CallLogger());
  }
  ConfiguredFormat() = format;
  if (format == LogFormat::kJson) spdlog::set_formatter(std::make_unique<JsonLineFormatter>());
  spdlog::set_level(spdlog::level::from_str(level));
}

void LogCall(const CallRecord& record) {
  const spdlog::level::level_enum level = record.code == "OK" ? spdlog::level::info : spdlog::level::warn;
  const std::shared_ptr<spdlog::logger> logger = CallLogger() ? CallLogger() : spdlog::default_logger();
  if (!logger->should_log(level)) return;
  if (ConfiguredFormat() == LogFormat::kJson) {
    std::string fields = StrCat(JsonField("request_id", record.request_id), ",", JsonField("method", record.method), ",",
                                JsonField("peer", record.peer), ",", JsonField("role", record.role), ",", JsonField("caller", record.caller), ",",
                                JsonField("code", record.code), ",\"latency_ms\":");
    char latency[32];
    std::snprintf(latency, sizeof latency, "%.3f", record.latency_ms);
    fields += latency;
    if (!record.message.empty()) fields += StrCat(",", JsonField("message", record.message));
    logger->log(level, "{}", fields);
    return;
  }
  const std::string who = StrCat("peer=", Escaped(record.peer, 100, false), " role=", record.role, " caller=",
                                 Escaped(record.caller, 64, false));
  if (record.message.empty()) {
    logger->log(level, "{} {} {} {:.2f} ms {}", Escaped(record.request_id, 64, false), record.method, record.code,
                record.latency_ms, who);
  } else {
    logger->log(level, "{} {} {} {:.2f} ms {}: {}", Escaped(record.request_id, 64, false), record.method, record.code,
                record.latency_ms, who, Escaped(record.message, kMaxLoggedMessage, /*quotes=*/false));
  }
}

std::string JsonEscaped(std::string_view text, std::size_t max_bytes) {
  static constexpr char kHex[] = "0123456789abcdef";
  const std::size_t kept = std::min(text.size(), max_bytes);
  std::string escaped;
  escaped.reserve(kept + 16);
  for (std::size_t i = 0; i < kept;) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c == '"' || c == '\\') {
      escaped += '\\';
      escaped += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      escaped += "\\u00";
      escaped += kHex[c >> 4];
      escaped += kHex[c & 0xf];
    } else if (c < 0x80) {
      escaped += static_cast<char>(c);
    } else if (const std::size_t length = Utf8SequenceLength(text.substr(0, kept), i); length > 0) {
      escaped.append(text.substr(i, length));
      i += length;
      continue;
    } else {
      escaped += "\\ufffd";
    }
    ++i;
  }
  if (text.size() > kept) escaped += StrCat("...(", text.size(), " bytes)");
  return escaped;
}

}  // namespace tandem::server
