#include "server/access_control.h"

#include <openssl/sha.h>

#include <cctype>
#include <fstream>
#include <sstream>

#include "core/common/quote.h"
#include "core/common/str_cat.h"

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

absl::StatusOr<AccessControl> AccessControl::FromTokensFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError(StrCat("--tokens: cannot read ", Quoted(path)));
  AccessControl access;
  access.enabled_ = true;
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
    if (key.rfind("sha256:", 0) == 0) {
      const std::string hex = key.substr(7);
      if (hex.size() != 64 || !IsLowerHex(hex)) return bad("sha256: needs 64 lower-case hex digits (sha256sum of the token)");
      access.role_of_token_hash_[hex] = *role;
    } else if (key.rfind("subject:", 0) == 0 && key.size() > 8) {
      access.role_of_subject_[key.substr(8)] = *role;
    } else {
      return bad(StrCat(Quoted(key), " is neither sha256:<hex> nor subject:<common name>"));
    }
  }
  if (access.role_of_token_hash_.empty() && access.role_of_subject_.empty()) {
    return absl::InvalidArgumentError(StrCat("--tokens ", path, ": no entries; nobody could call the server"));
  }
  return access;
}

Role AccessControl::RoleOf(const grpc::ServerContextBase& context) const {
  if (!enabled_) return Role::kAdmin;
  Role role = Role::kNone;
  const auto& metadata = context.client_metadata();
  if (const auto it = metadata.find("authorization"); it != metadata.end()) {
    const std::string_view value(it->second.data(), it->second.size());
    static constexpr std::string_view kBearer = "Bearer ";
    if (value.substr(0, kBearer.size()) == kBearer) {
      if (const auto found = role_of_token_hash_.find(Sha256Hex(value.substr(kBearer.size())));
          found != role_of_token_hash_.end()) {
        role = found->second;
      }
    }
  }
  if (const auto auth = context.auth_context(); auth && auth->IsPeerAuthenticated()) {
    for (const auto& name : auth->FindPropertyValues("x509_common_name")) {
      if (const auto found = role_of_subject_.find(std::string(name.data(), name.size())); found != role_of_subject_.end()) {
        role = std::max(role, found->second);
      }
    }
  }
  return role;
}

grpc::Status AccessControl::Require(const grpc::ServerContextBase& context, Role needed) const {
  const Role role = RoleOf(context);
  if (role >= needed) return grpc::Status::OK;
  if (role == Role::kNone) {
    return {grpc::StatusCode::UNAUTHENTICATED,
            "no known credentials: send `authorization: Bearer <token>` (tandem --token) or a client certificate the "
            "server knows"};
  }
  return {grpc::StatusCode::PERMISSION_DENIED,
          StrCat("this call needs the role ", ToString(needed), "; the caller's role is ", ToString(role))};
}

}  // namespace tandem::server
