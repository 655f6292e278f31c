#pragma once
// The server's plain-HTTP side (--metrics-listen) as a test reaches it: raw loopback connections, so that
// a test can also hold one open or send it nothing.

#include <filesystem>
#include <string>

namespace tandem::testing {

// A TCP connection to 127.0.0.1:`port`, or -1.
int ConnectLoopback(int port);

// The whole response to an HTTP GET of `path` on 127.0.0.1:`port`, status line first; "connect failed" or
// "send failed" when it cannot be asked.
std::string HttpGet(int port, const std::string& path);

// The port a server wrote to `file` (--metrics-port-file), waiting up to 5 s for it; 0 if none came.
int ReadPort(const std::filesystem::path& file);

}  // namespace tandem::testing
