#include "clients/cpp/connection.h"

#include <chrono>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace atom::client {

absl::StatusOr<std::string> ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open '", path, "'"));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::StatusOr<std::shared_ptr<Connection>> Connection::Create(const ClientOptions& options) {
  if (options.address.empty()) return absl::InvalidArgumentError("client: empty server address");
  if (options.timeout <= absl::ZeroDuration()) return absl::InvalidArgumentError("client: timeout must be > 0");
  if (options.tls_client_cert_pem.empty() != options.tls_client_key_pem.empty()) {
    return absl::InvalidArgumentError("client: give the TLS client certificate and key together");
  }
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.tls_root_certs_pem;
    ssl.pem_cert_chain = options.tls_client_cert_pem;
    ssl.pem_private_key = options.tls_client_key_pem;
    credentials = grpc::SslCredentials(ssl);
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  args.SetMaxSendMessageSize(options.max_message_bytes);
  if (!options.tls_server_name.empty()) args.SetSslTargetNameOverride(options.tls_server_name);
  std::shared_ptr<grpc::Channel> channel = grpc::CreateCustomChannel(options.address, credentials, args);
  if (channel == nullptr)
    return absl::InvalidArgumentError(absl::StrCat("client: cannot create a channel to '", options.address, "'"));
  return std::shared_ptr<Connection>(new Connection(options, std::move(channel)));
}

std::unique_ptr<grpc::ClientContext> Connection::NewStreamContext() const {
  auto context = std::make_unique<grpc::ClientContext>();
  if (!options_.auth_token.empty()) context->AddMetadata("authorization", "Bearer " + options_.auth_token);
  context->set_wait_for_ready(options_.wait_for_ready);
  return context;
}

std::unique_ptr<grpc::ClientContext> Connection::NewContext() const {
  std::unique_ptr<grpc::ClientContext> context = NewStreamContext();
  context->set_deadline(std::chrono::system_clock::now() + absl::ToChronoNanoseconds(options_.timeout));
  return context;
}

absl::Status Connection::ToStatus(const grpc::Status& status, std::string_view method) const {
  if (status.ok()) return absl::OkStatus();
  const auto code = static_cast<absl::StatusCode>(status.error_code());
  std::string message = status.error_message();
  if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    message = absl::StrFormat("no answer from %s within %s (deadline exceeded)%s", options_.address,
                              absl::FormatDuration(options_.timeout), message.empty() ? "" : ": " + message);
  } else if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
    message = absl::StrCat("server ", options_.address, " unavailable: ", message);
  }
  return absl::Status(code, absl::StrCat(std::string(method), ": ", message));
}

absl::Status Connection::WaitForConnected(absl::Duration timeout) const {
  const auto deadline = std::chrono::system_clock::now() + absl::ToChronoNanoseconds(timeout);
  if (channel_->WaitForConnected(deadline)) return absl::OkStatus();
  return absl::UnavailableError(
      absl::StrCat("server ", options_.address, " not reachable within ", absl::FormatDuration(timeout)));
}

}  // namespace atom::client
