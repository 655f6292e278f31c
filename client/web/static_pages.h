#pragma once
// The built page's files: / is the console, /worker/<id> the worker screen, /assets/ their scripts and
// styles. Pages are never cached (a new build is seen on reload); none may be framed by another site.

#include <httplib.h>

#include <string>

namespace tandem::web {

// Adds the routes for the page built into `directory`; an empty string, or what is missing.
std::string MountStaticPages(httplib::Server& server, const std::string& directory);

}  // namespace tandem::web
