#pragma once
// Who may call each method of the API: the one table (DESIGN.md, "Access"), by gRPC's full method name
// ("/tandem.v1.SceneService/ImportScene"). AccessControl::Require enforces it: a method the table does not
// name is refused to everyone. A test holds the table to the API's service descriptors, both ways.

#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "server/access_control.h"

namespace tandem::server {

// Every method of the tandem.v1 services and the least role that may call it (kNone: anyone, even without
// credentials).
const std::map<std::string, Role, std::less<>>& MethodRoles();

// The role `full_method` needs; nullopt for a method the table does not name.
std::optional<Role> RequiredRole(std::string_view full_method);

}  // namespace tandem::server
