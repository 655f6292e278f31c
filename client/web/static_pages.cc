#include "client/web/static_pages.h"

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

namespace tandem::web {
namespace {

void SetPageHeaders(httplib::Response& response) {
  response.set_header("Cache-Control", "no-cache");
  response.set_header("X-Content-Type-Options", "nosniff");
  response.set_header("Content-Security-Policy",
                      "default-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; frame-ancestors 'none'");
}

}  // namespace

std::string MountStaticPages(httplib::Server& server, const std::string& directory) {
  const std::filesystem::path root(directory);
  for (const char* needed : {"index.html", "worker.html", "assets"}) {
    if (!std::filesystem::exists(root / needed)) return std::string(needed) + " is missing (build the page first)";
  }
  // Read once: the pages are small, and a page must not change under a running server halfway.
  auto read = [](const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return std::make_shared<const std::string>(text.str());
  };
  auto console = read(root / "index.html");
  auto worker = read(root / "worker.html");
  server.Get("/", [console](const httplib::Request&, httplib::Response& response) {
    SetPageHeaders(response);
    response.set_content(*console, "text/html; charset=utf-8");
  });
  server.Get(R"(/worker/[A-Za-z0-9_.\-]{1,64})", [worker](const httplib::Request&, httplib::Response& response) {
    SetPageHeaders(response);
    response.set_content(*worker, "text/html; charset=utf-8");
  });
  server.Get("/healthz", [](const httplib::Request&, httplib::Response& response) {
    response.set_content("ok\n", "text/plain");
  });
  if (!server.set_mount_point("/assets", (root / "assets").string(), {{"Cache-Control", "no-cache"},
                                                                      {"X-Content-Type-Options", "nosniff"}})) {
    return "assets/ cannot be served";
  }
  return {};
}

}  // namespace tandem::web
