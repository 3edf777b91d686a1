// The server's secrets and credentials (internal to query/server): token
// and TLS files read with their permissions checked, the gRPC server
// credentials, and the bearer-token check, which runs on the call's
// metadata before gRPC reads its message wherever the credentials allow
// it (TLS, or gRPC's local credentials on 127.0.0.1, [::1], localhost and
// unix: addresses).
#ifndef ISODEX_QUERY_SERVER_SECURITY_H_
#define ISODEX_QUERY_SERVER_SECURITY_H_

#include <grpcpp/security/server_credentials.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "query/server.h"

namespace isodex {

struct ServerSecrets {
  std::string token;                             // empty: no token required
  std::string tls_cert, tls_key, tls_client_ca;  // PEM; empty without TLS
};

// Reads the token file and the TLS files of `options`. InvalidArgument
// naming the option and the file when one cannot be read, when a token
// file holds no token or one with whitespace, and when the token file or
// the TLS key can be read or written by other users (mode & 0006: the
// message gives the mode and the chmod that fixes it).
absl::StatusOr<ServerSecrets> ReadServerSecrets(const ServerOptions& options);

// A call refused by the token check before its handler ran: the gRPC
// method ("/isodex.v1.Isodex/GetPart") and the status.
using RefusedCall = std::function<void(std::string_view method, const absl::Status& status)>;

// The credentials the server listens with: TLS when configured; else
// local credentials on a local address that gRPC recognises (127.0.0.1,
// [::1], localhost, unix:), which allow the token check below; else
// insecure (other loopback addresses, --insecure). With a token, the
// check is installed on every credentials that takes one, and calls it
// refuses are passed to `on_refused` (when set); `token_checked_early`
// tells whether it was installed.
std::shared_ptr<grpc::ServerCredentials> ServerCredentialsFor(const ServerOptions& options,
                                                              const ServerSecrets& secrets,
                                                              RefusedCall on_refused,
                                                              bool* token_checked_early);

// The bearer-token rule for the value of a call's "authorization"
// metadata (nullopt when absent): OK for "Bearer TOKEN" (compared in
// constant time), else Unauthenticated saying what is wrong.
absl::Status CheckBearerToken(std::optional<std::string_view> authorization,
                              const std::string& token);

// Whether a call to the gRPC method `path` ("/package.Service/Method")
// needs the token: the isodex.v1.Isodex calls do; health and reflection
// stay open.
bool NeedsToken(std::string_view path);

}  // namespace isodex

#endif  // ISODEX_QUERY_SERVER_SECURITY_H_
