#include "query/server_security.h"

#include <fcntl.h>
#include <grpcpp/security/auth_metadata_processor.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/status_macros.h"

namespace isodex {
namespace {

// The whole file; InvalidArgument naming the option. A secret file that
// other users can read or write is refused.
absl::StatusOr<std::string> ReadOptionFile(const std::string& path, const char* option,
                                           bool secret) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    return absl::InvalidArgumentError(
        absl::StrCat(option, " ", path, ": cannot be read: ", std::strerror(errno)));
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return absl::InvalidArgumentError(absl::StrCat(option, " ", path, ": not a regular file"));
  }
  if (secret && (st.st_mode & (S_IROTH | S_IWOTH)) != 0) {
    ::close(fd);
    return absl::InvalidArgumentError(
        absl::StrFormat("%s %s: other users can read or write it (mode %04o); make it private with "
                        "chmod 600 %s",
                        option, path, st.st_mode & 07777, path));
  }
  std::string bytes;
  char buffer[8192];
  ssize_t n;
  while ((n = ::read(fd, buffer, sizeof buffer)) > 0) bytes.append(buffer, static_cast<size_t>(n));
  const int err = errno;
  ::close(fd);
  if (n < 0)
    return absl::InvalidArgumentError(
        absl::StrCat(option, " ", path, ": read error: ", std::strerror(err)));
  return bytes;
}

absl::StatusOr<std::string> ReadToken(const std::string& path) {
  ISODEX_ASSIGN_OR_RETURN(const std::string text, ReadOptionFile(path, "--token-file", true));
  std::string token(absl::StripAsciiWhitespace(text));
  if (token.empty())
    return absl::InvalidArgumentError(absl::StrCat("--token-file ", path, ": holds no token"));
  if (token.find_first_of(" \t\r\n") != std::string::npos)
    return absl::InvalidArgumentError(
        absl::StrCat("--token-file ", path, ": the token contains whitespace"));
  return token;
}

bool ConstantTimeEqual(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

// The token check on the call's metadata, run by gRPC before the message
// is read (a refused call never gets its body buffered).
class BearerTokenProcessor final : public grpc::AuthMetadataProcessor {
 public:
  BearerTokenProcessor(std::string token, RefusedCall on_refused)
      : token_(std::move(token)), on_refused_(std::move(on_refused)) {}
  bool IsBlocking() const override { return false; }  // no I/O: run inline
  grpc::Status Process(const InputMetadata& metadata, grpc::AuthContext*, OutputMetadata*,
                       OutputMetadata*) override {
    const auto path = metadata.find(":path");
    const std::string_view method =
        path != metadata.end() ? std::string_view(path->second.data(), path->second.size())
                               : std::string_view();
    if (path != metadata.end() && !NeedsToken(method)) return grpc::Status::OK;
    std::optional<std::string_view> authorization;
    if (const auto it = metadata.find("authorization"); it != metadata.end())
      authorization = std::string_view(it->second.data(), it->second.size());
    const absl::Status s = CheckBearerToken(authorization, token_);
    if (s.ok()) return grpc::Status::OK;
    if (on_refused_) on_refused_(method, s);
    return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, std::string(s.message()));
  }

 private:
  const std::string token_;
  const RefusedCall on_refused_;
};

// gRPC's local credentials accept these (LOCAL_TCP: 127.0.0.1 and ::1 only).
std::optional<grpc_local_connect_type> LocalConnectType(const std::string& listen) {
  if (absl::StartsWith(listen, "unix:")) return UDS;
  const std::string host = absl::AsciiStrToLower(listen.substr(0, listen.rfind(':')));
  if (host == "127.0.0.1" || host == "localhost" || host == "[::1]") return LOCAL_TCP;
  return std::nullopt;
}

}  // namespace

absl::StatusOr<ServerSecrets> ReadServerSecrets(const ServerOptions& o) {
  ServerSecrets s;
  if (!o.token_file.empty()) {
    ISODEX_ASSIGN_OR_RETURN(s.token, ReadToken(o.token_file));
  }
  if (o.tls_cert_file.empty()) return s;
  ISODEX_ASSIGN_OR_RETURN(s.tls_cert, ReadOptionFile(o.tls_cert_file, "--tls-cert", false));
  ISODEX_ASSIGN_OR_RETURN(s.tls_key, ReadOptionFile(o.tls_key_file, "--tls-key", true));
  if (!o.tls_client_ca_file.empty()) {
    ISODEX_ASSIGN_OR_RETURN(s.tls_client_ca,
                            ReadOptionFile(o.tls_client_ca_file, "--tls-client-ca", false));
  }
  return s;
}

std::shared_ptr<grpc::ServerCredentials> ServerCredentialsFor(const ServerOptions& options,
                                                              const ServerSecrets& secrets,
                                                              RefusedCall on_refused,
                                                              bool* token_checked_early) {
  std::shared_ptr<grpc::ServerCredentials> credentials;
  if (!secrets.tls_cert.empty()) {
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({secrets.tls_key, secrets.tls_cert});
    if (!secrets.tls_client_ca.empty()) {
      ssl.pem_root_certs = secrets.tls_client_ca;
      ssl.client_certificate_request = GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
    }
    credentials = grpc::SslServerCredentials(ssl);
  } else if (const auto local = LocalConnectType(options.listen)) {
    credentials = grpc::experimental::LocalServerCredentials(*local);
  } else {
    *token_checked_early = false;
    return grpc::InsecureServerCredentials();  // takes no metadata processor
  }
  *token_checked_early = !secrets.token.empty();
  if (*token_checked_early)
    credentials->SetAuthMetadataProcessor(
        std::make_shared<BearerTokenProcessor>(secrets.token, std::move(on_refused)));
  return credentials;
}

absl::Status CheckBearerToken(std::optional<std::string_view> authorization,
                              const std::string& token) {
  if (!authorization)
    return absl::UnauthenticatedError("missing authorization: Bearer token metadata");
  if (!ConstantTimeEqual(*authorization, "Bearer " + token))
    return absl::UnauthenticatedError("invalid bearer token");
  return absl::OkStatus();
}

bool NeedsToken(std::string_view path) { return absl::StartsWith(Sv(path), "/isodex.v1.Isodex/"); }

}  // namespace isodex
