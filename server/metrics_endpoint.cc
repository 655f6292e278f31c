#include "server/metrics_endpoint.h"

#include <httplib.h>

#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <future>
#include <cstring>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

namespace tandem::server {
namespace {

constexpr std::size_t kMaxRequestBytes = 8192;
constexpr time_t kTimeoutS = 2;
constexpr const char* kUsage = "GET /metrics\n";
constexpr int kBacklog = 128;

}  // namespace

absl::StatusOr<std::unique_ptr<MetricsEndpoint>> MetricsEndpoint::Start(const std::string& address,
                                                                       const Metrics& metrics) {
  const std::size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon + 1 == address.size()) {
    return absl::InvalidArgumentError(StrCat("--metrics-listen: ", Quoted(address), " is not host:port"));
  }
  std::string host = address.substr(0, colon);
  const std::string port_text = address.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const bool digits = port_text.size() <= 5 && std::all_of(port_text.begin(), port_text.end(), ::isdigit);
  const int port = digits ? std::stoi(port_text) : -1;
  if (port < 0 || port > 65535) {
    return absl::InvalidArgumentError(StrCat("--metrics-listen: ", Quoted(address), ": the port is not 0..65535"));
  }

  auto server = std::make_unique<httplib::Server>();
  // The pool is made on the serving thread; Start returns once it exists, so that the server's threads
  // are all there from the start (and a thread count read after it holds).
  auto pool_made = std::make_shared<std::promise<void>>();
  std::future<void> pool_ready = pool_made->get_future();
  server->new_task_queue = [pool_made] {
    auto* pool = new httplib::ThreadPool(kMetricsThreads);
    pool_made->set_value();
    return pool;
  };
  server->set_read_timeout(kTimeoutS, 0);
  server->set_write_timeout(kTimeoutS, 0);
  server->set_keep_alive_timeout(kTimeoutS);  // a connection that sends nothing
  server->set_keep_alive_max_count(1);  // one request per connection: a held connection frees its thread
  server->set_payload_max_length(kMaxRequestBytes);
  server->Get("/metrics", [&metrics](const httplib::Request&, httplib::Response& response) {
    response.set_content(metrics.Exposition(), "text/plain; version=0.0.4; charset=utf-8");
  });
  const auto not_found = [](const httplib::Request&, httplib::Response& response) {
    response.status = 404;
    response.set_content(kUsage, "text/plain");
  };
  server->Get(".*", not_found);
  const auto not_allowed = [](const httplib::Request&, httplib::Response& response) {
    response.status = 405;
    response.set_header("Allow", "GET, HEAD");
    response.set_content(kUsage, "text/plain");
  };
  server->Post(".*", not_allowed);
  server->Put(".*", not_allowed);
  server->Patch(".*", not_allowed);
  server->Delete(".*", not_allowed);
  server->Options(".*", not_allowed);

  // httplib listens with a backlog of 5: connections past it (a few idle clients) would wait out a SYN
  // retransmission, a second or more. The socket is listened on again with a backlog of its own.
  int listen_fd = -1;
  server->set_socket_options([&listen_fd](socket_t socket) {
    listen_fd = socket;
    httplib::default_socket_options(socket);
  });
  int bound = port;
  if (port == 0) {
    bound = server->bind_to_any_port(host);
    if (bound <= 0) bound = -1;
  } else if (!server->bind_to_port(host, port)) {
    bound = -1;
  }
  if (bound < 0 || listen_fd < 0 || ::listen(listen_fd, kBacklog) != 0) {
    return absl::UnavailableError(StrCat("--metrics-listen: cannot listen on ", Quoted(address), ": ", std::strerror(errno)));
  }
  auto endpoint = std::unique_ptr<MetricsEndpoint>(new MetricsEndpoint(std::move(server), bound));
  if (pool_ready.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    return absl::UnavailableError("--metrics-listen: the metrics server did not start serving");
  }
  return endpoint;
}

MetricsEndpoint::MetricsEndpoint(std::unique_ptr<httplib::Server> server, int port)
    : server_(std::move(server)), port_(port) {
  thread_ = std::thread([this] { server_->listen_after_bind(); });
}

MetricsEndpoint::~MetricsEndpoint() {
  server_->stop();
  if (thread_.joinable()) thread_.join();
}

}  // namespace tandem::server
