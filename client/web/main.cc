// tandem-web: the browser's console (/) and worker screen (/worker/<id>), served over HTTP and bridged to
// tandem-server's public gRPC API (client/web/api_bridge.h). A caller of the API like the CLI: it holds no
// state of the cell, and every change a page makes is a call the server checks.

#include <httplib.h>

#include <csignal>
#include <iostream>
#include <optional>
#include <string>

#include "CLI/CLI.hpp"
#include "client/cli.h"
#include "client/web/api_bridge.h"
#include "client/web/static_pages.h"
#include "core/common/port_file.h"
#include "core/common/shipped_data.h"

namespace {

httplib::Server* serving = nullptr;

void StopServing(int) {
  if (serving) serving->stop();
}

// What tandem-web is told on its command line.
struct WebOptions {
  tandem::client::GlobalOptions connection;
  std::string listen = "127.0.0.1:8080";
  std::string assets = tandem::ShippedDataFile(TANDEM_WEB_ASSETS_FROM_BINARY, "");
  tandem::web::BridgeOptions bridge;
  double call_timeout_s = 120;
  double keep_alive_s = 5;
  std::string port_file;
};

void AddOptions(CLI::App& app, WebOptions& options) {
  app.add_option("--server", options.connection.server, "tandem-server address, host:port")
      ->envname("TANDEM_SERVER")
      ->capture_default_str();
  app.add_option("--listen", options.listen, "HTTP address to serve on, host:port (port 0: any free one, printed)")
      ->capture_default_str();
  tandem::client::AddConnectionOptions(app, options.connection);
  app.add_option("--assets", options.assets, "directory of the built page (index.html, worker.html, assets/)")
      ->check(CLI::ExistingDirectory)
      ->capture_default_str();
  app.add_option("--max-streams", options.bridge.max_streams, "open streams, all browsers together")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--call-timeout", options.call_timeout_s, "deadline of a unary call, seconds")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--keep-alive", options.keep_alive_s,
                 "seconds between keep-alive comments on a quiet stream (how soon a browser that left is noticed)")
      ->check(CLI::Range(0.05, 60.0))
      ->capture_default_str();
  app.add_option("--port-file", options.port_file, "write the HTTP port listened on to this file once serving");
}

struct ListenAddress {
  std::string host;
  int port = 0;
};

// --listen's host and port; nothing (and the reason on stderr) when it is not host:port.
std::optional<ListenAddress> ParseListen(const std::string& listen) {
  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon + 1 == listen.size() ||
      listen.find_first_not_of("0123456789", colon + 1) != std::string::npos || listen.size() - colon > 6) {
    std::cerr << "tandem-web: --listen " << listen << ": expected host:port\n";
    return std::nullopt;
  }
  const int port = std::stoi(listen.substr(colon + 1));
  if (port > 65535) {
    std::cerr << "tandem-web: --listen " << listen << ": the port is not 0..65535\n";
    return std::nullopt;
  }
  return ListenAddress{listen.substr(0, colon), port};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"tandem-web: the cell's console and worker screen in a browser, over tandem-server's API"};
  WebOptions options;
  AddOptions(app, options);
  CLI11_PARSE(app, argc, argv);
  const auto address = ParseListen(options.listen);
  if (!address) return tandem::client::kExitUsage;
  const std::string& host = address->host;
  const int port = address->port;

  // The browser's token, or tandem-web's own, goes on each call: the channel carries none of its own.
  options.bridge.fallback_token = options.connection.token;
  options.bridge.call_timeout = std::chrono::milliseconds(static_cast<long long>(options.call_timeout_s * 1000));
  options.bridge.keep_alive = std::chrono::milliseconds(static_cast<long long>(options.keep_alive_s * 1000));
  options.connection.token.clear();
  tandem::web::ApiBridge bridge(tandem::client::Channel(options.connection), options.bridge);

  httplib::Server server;
  // Every open stream holds a thread while it lasts; unary calls get threads beside them.
  const std::size_t threads = options.bridge.max_streams + 16;
  server.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  server.set_payload_max_length(1 << 20);
  server.set_read_timeout(10, 0);
  server.set_write_timeout(10, 0);
  bridge.Mount(server);
  if (auto mounted = tandem::web::MountStaticPages(server, options.assets); !mounted.empty()) {
    std::cerr << "tandem-web: --assets " << options.assets << ": " << mounted << "\n";
    return tandem::client::kExitInputError;
  }

  const int bound = port == 0 ? server.bind_to_any_port(host) : (server.bind_to_port(host, port) ? port : -1);
  if (bound <= 0) {
    std::cerr << "tandem-web: cannot listen on " << options.listen << " (address in use or invalid?)\n";
    return tandem::client::kExitUnreachable;
  }
  serving = &server;
  // A browser that left mid-stream must cost a failed write, never the process.
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGINT, StopServing);
  std::signal(SIGTERM, StopServing);
  if (!options.port_file.empty() && !tandem::WritePortFile(options.port_file, bound)) {
    std::cerr << "tandem-web: --port-file " << options.port_file << ": cannot be written\n";
    return tandem::client::kExitInputError;
  }
  std::cout << "tandem-web: serving http://" << host << ":" << bound << "/ (console) and /worker/<id> (worker screen)"
            << " for tandem-server " << options.connection.server << std::endl;
  server.listen_after_bind();
  serving = nullptr;
  return 0;
}
