#include "server/transport_security.h"

#include <grpcpp/security/server_credentials.h>

#include "core/common/str_cat.h"
#include "proto/convert/json_files.h"

namespace tandem::server {
namespace {

// The file's text, or NOT_FOUND naming the flag that gave it.
absl::StatusOr<std::string> ReadPem(const std::string& path, std::string_view flag) {
  auto text = convert::ReadTextFile(path);
  if (!text.ok()) return absl::NotFoundError(StrCat(flag, ": ", text.status().message()));
  return text;
}

}  // namespace

bool IsLoopbackAddress(std::string_view listen) {
  const size_t colon = listen.rfind(':');
  std::string_view host = colon == std::string_view::npos ? listen : listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentialsFor(const std::string& cert,
                                                                             const std::string& key,
                                                                             const std::string& client_ca) {
  if (cert.empty()) return grpc::InsecureServerCredentials();
  auto chain = ReadPem(cert, "--tls-cert");
  if (!chain.ok()) return chain.status();
  auto private_key = ReadPem(key, "--tls-key");
  if (!private_key.ok()) return private_key.status();
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back({*private_key, *chain});
  if (!client_ca.empty()) {
    auto roots = ReadPem(client_ca, "--tls-client-ca");
    if (!roots.ok()) return roots.status();
    options.pem_root_certs = *roots;
    options.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(options);
}

}  // namespace tandem::server
