// The client side of atomd: one channel to a server plus the rules every call follows.
//
//  - Deadlines on every call: each unary call gets `timeout`; on a stream, each round trip
//    (request written → response read) gets `timeout`, enforced by a watchdog that cancels
//    the stream (the stream then reports DEADLINE_EXCEEDED and is reopened by the next call).
//  - Clear errors: grpc::Status → absl::Status with the same code and a message
//    "<Service>/<Method>: <server's message>" (the server names the field and the reason);
//    transport failures say which address could not be reached or did not answer in time.
//  - Authentication: `auth_token` is sent as `authorization: Bearer <token>` on every call;
//    TLS with a CA bundle, optional client certificate (mutual TLS) and server-name override.
//
// A Connection is thread-safe and cheap to share (std::shared_ptr); clients made from it may
// be used from different threads, each client object from one thread at a time.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace atom::client {

struct ClientOptions {
  // host:port of atomd.
  std::string address = "127.0.0.1:50051";
  // Deadline of each unary call and of each stream round trip.
  absl::Duration timeout = absl::Seconds(30);
  // true: a call waits (within its deadline) for the server to become reachable instead of
  // failing at once with UNAVAILABLE.
  bool wait_for_ready = false;
  // Non-empty: sent as `authorization: Bearer <token>`.
  std::string auth_token;
  // TLS: `tls` on, with these PEM contents (empty root certs = the system's roots).
  bool tls = false;
  std::string tls_root_certs_pem;
  std::string tls_client_cert_pem;  // mutual TLS: certificate and key together
  std::string tls_client_key_pem;
  // Expected server name in its certificate, if it differs from the address's host.
  std::string tls_server_name;
  // Largest message received or sent (bytes).
  int max_message_bytes = 64 << 20;
};

// Reads a whole file (PEM, token); NotFound if it cannot be opened.
absl::StatusOr<std::string> ReadTextFile(const std::string& path);

class Connection {
 public:
  // InvalidArgument for inconsistent options (e.g. a client key without a certificate).
  // Connecting is lazy: an unreachable server shows up as UNAVAILABLE on the first call.
  static absl::StatusOr<std::shared_ptr<Connection>> Create(const ClientOptions& options);

  const ClientOptions& options() const { return options_; }
  const std::shared_ptr<grpc::Channel>& channel() const { return channel_; }

  // A context with the deadline (now + timeout), the token and wait_for_ready set.
  std::unique_ptr<grpc::ClientContext> NewContext() const;
  // The same without a deadline (streams: the watchdog bounds each round trip).
  std::unique_ptr<grpc::ClientContext> NewStreamContext() const;

  // grpc::Status → absl::Status, message prefixed with the method; a DEADLINE_EXCEEDED or
  // UNAVAILABLE message says what went wrong in words.
  absl::Status ToStatus(const grpc::Status& status, std::string_view method) const;

  // Waits until the channel is connected (or the deadline passes): UNAVAILABLE then.
  absl::Status WaitForConnected(absl::Duration timeout) const;

 private:
  Connection(ClientOptions options, std::shared_ptr<grpc::Channel> channel)
      : options_(std::move(options)), channel_(std::move(channel)) {}

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
};

}  // namespace atom::client
