#include "server/metrics_endpoint.h"

#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string_view>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::server {
namespace {

constexpr std::size_t kMaxRequestBytes = 8192;
constexpr int kReadTimeoutS = 2;

void SendAll(int connection, std::string_view data) {
  while (!data.empty()) {
    const ssize_t sent = ::send(connection, data.data(), data.size(), MSG_NOSIGNAL);
    if (sent < 0 && errno == EINTR) continue;
    if (sent <= 0) return;
    data.remove_prefix(static_cast<std::size_t>(sent));
  }
}

std::string Response(std::string_view status, std::string_view content_type, std::string_view body, bool with_body) {
  std::string response = StrCat("HTTP/1.1 ", status, "\r\nContent-Type: ", content_type,
                                "\r\nContent-Length: ", body.size(), "\r\nConnection: close\r\n\r\n");
  if (with_body) response += body;
  return response;
}

}  // namespace

absl::StatusOr<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(const std::string& address,
                                                                       const Metrics& metrics) {
  const std::size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon + 1 == address.size()) {
    return absl::InvalidArgumentError(StrCat("--metrics-listen: ", Quoted(address), " is not host:port"));
  }
  std::string host = address.substr(0, colon);
  const std::string port = address.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  if (const int error = ::getaddrinfo(host.empty() ? nullptr : host.c_str(), port.c_str(), &hints, &found); error != 0) {
    return absl::InvalidArgumentError(StrCat("--metrics-listen: ", Quoted(address), ": ", ::gai_strerror(error)));
  }
  int listen_fd = -1;
  std::string bind_error = "no address";
  for (const addrinfo* candidate = found; candidate != nullptr && listen_fd < 0; candidate = candidate->ai_next) {
    const int fd = ::socket(candidate->ai_family, candidate->ai_socktype | SOCK_CLOEXEC, candidate->ai_protocol);
    if (fd < 0) continue;
    const int yes = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    if (::bind(fd, candidate->ai_addr, candidate->ai_addrlen) == 0 && ::listen(fd, 16) == 0) {
      listen_fd = fd;
    } else {
      bind_error = std::strerror(errno);
      ::close(fd);
    }
  }
  ::freeaddrinfo(found);
  if (listen_fd < 0) {
    return absl::UnavailableError(StrCat("--metrics-listen: cannot listen on ", Quoted(address), ": ", bind_error));
  }
  sockaddr_storage bound{};
  socklen_t length = sizeof bound;
  ::getsockname(listen_fd, reinterpret_cast<sockaddr*>(&bound), &length);
  const int bound_port = bound.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port)
                                                     : ntohs(reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
  const int stop_fd = ::eventfd(0, EFD_CLOEXEC);
  if (stop_fd < 0) {
    ::close(listen_fd);
    return absl::UnavailableError(StrCat("--metrics-listen: eventfd: ", std::strerror(errno)));
  }
  return std::unique_ptr<MetricsEndpoint>(new MetricsEndpoint(listen_fd, stop_fd, bound_port, metrics));
}

MetricsEndpoint::MetricsEndpoint(int listen_fd, int stop_fd, int port, const Metrics& metrics)
    : listen_fd_(listen_fd), stop_fd_(stop_fd), port_(port), metrics_(metrics), thread_([this] { Serve(); }) {}

MetricsEndpoint::~MetricsEndpoint() {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t written = ::write(stop_fd_, &one, sizeof one);
  thread_.join();
  ::close(listen_fd_);
  ::close(stop_fd_);
}

void MetricsEndpoint::Serve() {
  while (true) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if (fds[1].revents != 0) return;
    if ((fds[0].revents & POLLIN) == 0) continue;
    const int connection = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (connection < 0) continue;
    Answer(connection);
    ::close(connection);
  }
}

void MetricsEndpoint::Answer(int connection) const {
  const timeval timeout{kReadTimeoutS, 0};
  ::setsockopt(connection, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  ::setsockopt(connection, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof timeout);
  std::string request;
  char buffer[1024];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < kMaxRequestBytes) {
    const ssize_t got = ::recv(connection, buffer, sizeof buffer, 0);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    request.append(buffer, static_cast<std::size_t>(got));
  }
  const std::string_view line = std::string_view(request).substr(0, request.find("\r\n"));
  const std::size_t first_space = line.find(' ');
  const std::size_t second_space = line.find(' ', first_space == std::string_view::npos ? 0 : first_space + 1);
  if (first_space == std::string_view::npos || second_space == std::string_view::npos) {
    SendAll(connection, Response("400 Bad Request", "text/plain", "not an HTTP request\n", true));
    return;
  }
  const std::string_view method = line.substr(0, first_space);
  const std::string_view target = line.substr(first_space + 1, second_space - first_space - 1);
  const bool head = method == "HEAD";
  if (method != "GET" && !head) {
    SendAll(connection, Response("405 Method Not Allowed", "text/plain", "GET /metrics\n", true));
  } else if (target != "/metrics" && target.rfind("/metrics?", 0) != 0) {
    SendAll(connection, Response("404 Not Found", "text/plain", "GET /metrics\n", !head));
  } else {
    SendAll(connection,
            Response("200 OK", "text/plain; version=0.0.4; charset=utf-8", metrics_.Exposition(), !head));
  }
}

}  // namespace tandem::server
