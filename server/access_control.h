#pragma once
// Who may call what. Callers have roles (DESIGN.md, "Access"): `viewer` reads and watches, `operator` also
// plans, runs executions, connects workers and reports what moves in the cell (the human, the robot, the
// objects it handles), `admin` also edits the scene (import, create, delete, slots). A caller's role comes
// from its bearer token (metadata `authorization: Bearer <token>`, looked up by its SHA-256 in the tokens
// file) or from its client certificate's common name (mTLS). Every RPC handler asks Require() first, with
// its method's name: the roles are in one table, server/method_roles.h.
//
// The tokens file, one entry per line ('#' starts a comment):
//   sha256:<64 hex digits of the token's SHA-256> <viewer|operator|admin> [name] [workers=<id>,<id>...]
//   subject:<client certificate common name> <viewer|operator|admin> [name] [workers=<id>,<id>...]
// `name` is what the call log shows for the caller (the key's kind and first digits without one);
// `workers=` lists the worker ids the entry may connect as (ConnectWorker): an HMI's token may then be
// the human and never the robot. Without it, an operator entry may be any worker.
//
// Wrong tokens are slowed: a peer address that presents more than `burst` unknown tokens (refilled at
// `per_second`) has every call refused RESOURCE_EXHAUSTED until the bucket refills, before any token of it
// is looked at, so guessing runs at `per_second`.
// Without a tokens file access control is off and every caller is admin: the server allows that on a
// loopback address only (or with --insecure).

#include <grpcpp/server_context.h>

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace tandem::server {

enum class Role { kNone, kViewer, kOperator, kAdmin };

std::string_view ToString(Role role);

// Who a caller is, as the tokens file knows it.
struct Caller {
  Role role = Role::kNone;
  std::string name;  // the entry's name; "anonymous" without credentials, "admin" with access control off
  // The worker ids it may connect as; nullopt: any.
  std::optional<std::set<std::string>> workers;
};

struct AuthFailureLimit {
  double burst = 20;
  double per_second = 2;
};

class AccessControl {
 public:
  // Off: every caller is admin.
  AccessControl() = default;
  // INVALID_ARGUMENT naming the line for a malformed entry; NOT_FOUND for a file that cannot be read.
  static absl::StatusOr<AccessControl> FromTokensFile(const std::string& path, AuthFailureLimit limit = {});

  bool enabled() const { return enabled_; }
  // The caller's role: from its token or certificate; kNone when it presents neither or an unknown one.
  Role RoleOf(const grpc::ServerContextBase& context) const { return Identify(context).role; }
  // The caller's entry: role, name and the workers it may be.
  Caller Identify(const grpc::ServerContextBase& context) const;
  // OK when the caller's role is at least what `method` (gRPC's full name) needs in the one table
  // (server/method_roles.h); UNAUTHENTICATED without a known token or certificate, PERMISSION_DENIED naming
  // the method's role and the caller's otherwise, or for a method the table does not name;
  // RESOURCE_EXHAUSTED while its peer address has presented too many unknown tokens.
  grpc::Status Require(const grpc::ServerContextBase& context, std::string_view method) const;
  // OK when `caller` (Identify's) may connect as `worker_id` (its entry's workers= list, if any);
  // PERMISSION_DENIED naming the entry and the workers it may be otherwise.
  static grpc::Status RequireWorker(const Caller& caller, const std::string& worker_id);
  // Who the caller is, for a caller that asks (AccessService.GetCaller): OK with role kNone for one without
  // credentials. An unknown token counts against its peer as in Require, and a throttled peer is refused
  // RESOURCE_EXHAUSTED: asking is no way around the limit on guessing.
  grpc::Status Recognize(const grpc::ServerContextBase& context, Caller* caller) const;

 private:
  struct Bucket {
    double tokens = 0;
    std::chrono::steady_clock::time_point at;
  };
  // Refills `peer`'s bucket to now; true while it is empty.
  bool Throttled(const std::string& peer) const;
  void CountFailure(const std::string& peer) const;

  bool enabled_ = false;
  std::map<std::string, Caller> by_token_hash_;  // lower-case hex SHA-256 -> entry
  std::map<std::string, Caller> by_subject_;     // certificate common name -> entry
  AuthFailureLimit limit_;
  // Unknown tokens per peer address; mutable: counting failures is not a change of who may do what.
  mutable std::shared_ptr<std::mutex> failures_mutex_ = std::make_shared<std::mutex>();
  mutable std::map<std::string, Bucket> failures_;
};

// Lower-case hex SHA-256 of `text` (what the tokens file holds instead of the tokens).
std::string Sha256Hex(std::string_view text);

}  // namespace tandem::server
