#include "server/access_control.h"

#include <openssl/sha.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include "core/common/quote.h"
#include "core/common/str_cat.h"
#include "server/method_roles.h"

namespace tandem::server {
namespace {

std::optional<Role> RoleNamed(std::string_view name) {
  if (name == "viewer") return Role::kViewer;
  if (name == "operator") return Role::kOperator;
  if (name == "admin") return Role::kAdmin;
  return std::nullopt;
}

bool IsLowerHex(std::string_view text) {
  for (char c : text) {
    if (!std::isdigit(static_cast<unsigned char>(c)) && (c < 'a' || c > 'f')) return false;
  }
  return true;
}

}  // namespace

std::string_view ToString(Role role) {
  switch (role) {
    case Role::kViewer: return "viewer";
    case Role::kOperator: return "operator";
    case Role::kAdmin: return "admin";
    case Role::kNone: break;
  }
  return "none";
}

std::string Sha256Hex(std::string_view text) {
  unsigned char digest[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), digest);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned char byte : digest) {
    hex += kHex[byte >> 4];
    hex += kHex[byte & 0xf];
  }
  return hex;
}

absl::StatusOr<AccessControl> AccessControl::FromTokensFile(const std::string& path, AuthFailureLimit limit) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(StrCat("--tokens: cannot read ", Quoted(path)));
  AccessControl access;
  access.enabled_ = true;
  access.limit_ = limit;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (const size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::string key, role_name;
    if (!(fields >> key)) continue;  // blank or comment
    const auto bad = [&](std::string_view why) {
      return absl::InvalidArgumentError(StrCat("--tokens ", path, " line ", number, ": ", why));
    };
    if (!(fields >> role_name)) return bad("give a key and a role (viewer, operator or admin)");
    const std::optional<Role> role = RoleNamed(role_name);
    if (!role) return bad(StrCat("role ", Quoted(role_name), " is not viewer, operator or admin"));
    Caller caller{*role, {}, std::nullopt};
    for (std::string field; fields >> field;) {
      static constexpr std::string_view kWorkers = "workers=";
      if (field.rfind(kWorkers, 0) == 0) {
        std::set<std::string> workers;
        std::istringstream ids(field.substr(kWorkers.size()));
        for (std::string id; std::getline(ids, id, ',');) {
          if (!id.empty()) workers.insert(id);
        }
        if (workers.empty()) return bad("workers= names no worker id");
        caller.workers = std::move(workers);
      } else if (caller.name.empty()) {
        caller.name = field;
      } else {
        return bad(StrCat("unexpected ", Quoted(field), " after the name (give [name] [workers=a,b])"));
      }
    }
    if (key.rfind("sha256:", 0) == 0) {
      const std::string hex = key.substr(7);
      if (hex.size() != 64 || !IsLowerHex(hex)) return bad("sha256: needs 64 lower-case hex digits (sha256sum of the token)");
      if (caller.name.empty()) caller.name = StrCat("sha256:", hex.substr(0, 8));
      access.by_token_hash_[hex] = std::move(caller);
    } else if (key.rfind("subject:", 0) == 0 && key.size() > 8) {
      if (caller.name.empty()) caller.name = key;
      access.by_subject_[key.substr(8)] = std::move(caller);
    } else {
      return bad(StrCat(Quoted(key), " is neither sha256:<hex> nor subject:<common name>"));
    }
  }
  if (access.by_token_hash_.empty() && access.by_subject_.empty()) {
    return absl::InvalidArgumentError(StrCat("--tokens ", path, ": no entries; nobody could call the server"));
  }
  return access;
}

namespace {

// The address of a peer ("ipv4:127.0.0.1:5123" -> "ipv4:127.0.0.1"): its connections share one bucket.
std::string PeerAddress(const std::string& peer) {
  const size_t colon = peer.rfind(':');
  return colon == std::string::npos || colon < peer.find(':') + 1 ? peer : peer.substr(0, colon);
}

}  // namespace

Caller AccessControl::Identify(const grpc::ServerContextBase& context) const {
  if (!enabled_) return {Role::kAdmin, "admin", std::nullopt};
  Caller caller{Role::kNone, "anonymous", std::nullopt};
  const auto& metadata = context.client_metadata();
  if (const auto it = metadata.find("authorization"); it != metadata.end()) {
    const std::string_view value(it->second.data(), it->second.size());
    static constexpr std::string_view kBearer = "Bearer ";
    if (value.substr(0, kBearer.size()) == kBearer) {
      if (const auto found = by_token_hash_.find(Sha256Hex(value.substr(kBearer.size())));
          found != by_token_hash_.end()) {
        caller = found->second;
      }
    }
  }
  if (const auto auth = context.auth_context(); auth && auth->IsPeerAuthenticated()) {
    for (const auto& name : auth->FindPropertyValues("x509_common_name")) {
      if (const auto found = by_subject_.find(std::string(name.data(), name.size()));
          found != by_subject_.end() && found->second.role > caller.role) {
        caller = found->second;
      }
    }
  }
  return caller;
}

bool AccessControl::Throttled(const std::string& peer) const {
  std::lock_guard lock(*failures_mutex_);
  const auto found = failures_.find(peer);
  if (found == failures_.end()) return false;
  Bucket& bucket = found->second;
  const auto now = std::chrono::steady_clock::now();
  bucket.tokens = std::min(limit_.burst, bucket.tokens + limit_.per_second * std::chrono::duration<double>(now - bucket.at).count());
  bucket.at = now;
  if (bucket.tokens >= limit_.burst) {
    failures_.erase(found);  // full again: forgotten, so that the map holds only recent guessers
    return false;
  }
  return bucket.tokens < 1.0;
}

void AccessControl::CountFailure(const std::string& peer) const {
  std::lock_guard lock(*failures_mutex_);
  auto [found, added] = failures_.try_emplace(peer, Bucket{limit_.burst, std::chrono::steady_clock::now()});
  found->second.tokens = std::max(0.0, found->second.tokens - 1.0);
}

grpc::Status AccessControl::Recognize(const grpc::ServerContextBase& context, Caller* caller) const {
  if (!enabled_) {
    *caller = Identify(context);
    return grpc::Status::OK;
  }
  const std::string peer = PeerAddress(context.peer());
  if (Throttled(peer)) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            StrCat("too many unknown tokens from ", Escaped(peer, 64, false), "; calls from it are refused for a while (",
                   limit_.per_second, " per second)")};
  }
  *caller = Identify(context);
  if (caller->role == Role::kNone && context.client_metadata().count("authorization")) CountFailure(peer);
  return grpc::Status::OK;
}

grpc::Status AccessControl::Require(const grpc::ServerContextBase& context, std::string_view method) const {
  const std::optional<Role> required = RequiredRole(method);
  if (!required) {
    // A handler whose method the table forgot: refused to everyone, access control on or off.
    return {grpc::StatusCode::PERMISSION_DENIED, StrCat(Escaped(method, 128, false), " is in no role table")};
  }
  const Role needed = *required;
  if (!enabled_) return grpc::Status::OK;
  Caller caller;
  if (grpc::Status throttled = Recognize(context, &caller); !throttled.ok()) return throttled;
  const Role role = caller.role;
  if (role >= needed) return grpc::Status::OK;
  if (role == Role::kNone) {
    return {grpc::StatusCode::UNAUTHENTICATED,
            "no known credentials: send `authorization: Bearer <token>` (tandem --token) or a client certificate the "
            "server knows"};
  }
  return {grpc::StatusCode::PERMISSION_DENIED,
          StrCat("this call needs the role ", ToString(needed), "; the caller's role is ", ToString(role))};
}

grpc::Status AccessControl::RequireWorker(const Caller& caller, const std::string& worker_id) {
  if (!caller.workers || caller.workers->count(worker_id)) return grpc::Status::OK;
  std::string allowed;
  for (const std::string& id : *caller.workers) allowed += StrCat(allowed.empty() ? "" : ", ", id);
  return {grpc::StatusCode::PERMISSION_DENIED,
          StrCat("worker_id: ", Quoted(worker_id), ": the credentials of ", Escaped(caller.name, 64, false),
                 " may connect as ", allowed, " only")};
}

}  // namespace tandem::server
