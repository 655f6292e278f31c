#pragma once
// The listening socket's security: TLS (optionally requiring and verifying client certificates) or
// plaintext, and which addresses may go without it.

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace tandem::server {

// Whether `listen` (host:port) is reachable from this machine only: 127.x.x.x, [::1] or localhost.
bool IsLoopbackAddress(std::string_view listen);

// TLS from the PEM files when `cert` is given (client certificates required and verified against
// `client_ca` when that is given), plaintext otherwise. NOT_FOUND naming a file that cannot be read.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentialsFor(const std::string& cert,
                                                                             const std::string& key,
                                                                             const std::string& client_ca);

}  // namespace tandem::server
