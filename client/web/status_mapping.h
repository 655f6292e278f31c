#pragma once
// How a gRPC status reads over HTTP: the status code a browser's fetch sees, and the code's name.

#include <grpcpp/support/status.h>

#include <string_view>

namespace tandem::web {

// 400 INVALID_ARGUMENT / OUT_OF_RANGE, 401, 403, 404, 409 FAILED_PRECONDITION / ABORTED / ALREADY_EXISTS,
// 429 RESOURCE_EXHAUSTED, 499 CANCELLED, 501, 503, 504, 500 otherwise.
int HttpStatusOf(grpc::StatusCode code);
std::string_view CodeName(grpc::StatusCode code);

}  // namespace tandem::web
