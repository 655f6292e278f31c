#pragma once
// Who may call what. Callers have roles (DESIGN.md, "Access"): `viewer` reads and watches, `operator` also
// plans, runs executions, connects workers and reports what moves in the cell (the human, the robot, the
// objects it handles), `admin` also edits the scene (import, create, delete, slots). A caller's role comes
// from its bearer token (metadata `authorization: Bearer <token>`, looked up by its SHA-256 in the tokens
// file) or from its client certificate's common name (mTLS). Every RPC handler asks Require() for its
// method's role first.
//
// The tokens file, one entry per line ('#' starts a comment):
//   sha256:<64 hex digits of the token's SHA-256> <viewer|operator|admin> [name]
//   subject:<client certificate common name> <viewer|operator|admin> [name]
// Without a tokens file access control is off and every caller is admin: the server allows that on a
// loopback address only (or with --insecure).

#include <grpcpp/server_context.h>

#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace tandem::server {

enum class Role { kNone, kViewer, kOperator, kAdmin };

std::string_view ToString(Role role);

class AccessControl {
 public:
  // Off: every caller is admin.
  AccessControl() = default;
  // INVALID_ARGUMENT naming the line for a malformed entry; NOT_FOUND for a file that cannot be read.
  static absl::StatusOr<AccessControl> FromTokensFile(const std::string& path);

  bool enabled() const { return enabled_; }
  // The caller's role: from its token or certificate; kNone when it presents neither or an unknown one.
  Role RoleOf(const grpc::ServerContextBase& context) const;
  // OK when the caller's role is at least `needed`; UNAUTHENTICATED without a known token or certificate,
  // PERMISSION_DENIED naming the method's role and the caller's otherwise.
  grpc::Status Require(const grpc::ServerContextBase& context, Role needed) const;

 private:
  bool enabled_ = false;
  std::map<std::string, Role> role_of_token_hash_;  // lower-case hex SHA-256 -> role
  std::map<std::string, Role> role_of_subject_;     // certificate common name -> role
};

// Lower-case hex SHA-256 of `text` (what the tokens file holds instead of the tokens).
std::string Sha256Hex(std::string_view text);

}  // namespace tandem::server
