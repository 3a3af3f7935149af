// RequestIds<Response>: idempotent creation for clients that retry (CreateEnv's and
// CreateSession's `request_id`). A create whose reply was lost (a deadline, a dropped
// connection) would otherwise leave an env or session that holds a slot until idle reclamation
// and that the client cannot find; with a request_id the retry gets the first call's reply.
//
// Per request_id: while the first call runs, a retry is ABORTED (retry later); once it
// succeeded, a retry with the same request body gets the stored response and a different body
// is FAILED_PRECONDITION; a failed first call leaves nothing (the retry runs afresh). The entry
// lives as long as the env or session it created (Forget when that is closed or reclaimed), so
// the table never holds more entries than the open envs/sessions plus the calls in progress.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/message.h>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace atom::server {

inline constexpr int kMaxRequestIdBytes = 128;

// A hash of `request` without its request_id field (deterministic serialisation), to tell a
// retry of the same call from another call that reuses the id.
inline std::uint64_t FingerprintWithoutRequestId(const google::protobuf::Message& request) {
  std::unique_ptr<google::protobuf::Message> copy(request.New());
  copy->CopyFrom(request);
  if (const auto* field = copy->GetDescriptor()->FindFieldByName("request_id"); field != nullptr) {
    copy->GetReflection()->ClearField(copy.get(), field);
  }
  std::string bytes;
  {
    google::protobuf::io::StringOutputStream out(&bytes);
    google::protobuf::io::CodedOutputStream coded(&out);
    coded.SetSerializationDeterministic(true);
    copy->SerializeToCodedStream(&coded);
  }
  return std::hash<std::string>{}(bytes);
}

template <typename Response>
class RequestIds {
 public:
  // `field` names the request_id field in errors, e.g. "request_id".
  // Returns: OkStatus with *replay set → answer *replay and create nothing; OkStatus with
  // *replay empty → create, then Done() or Abandon(); an error → answer it.
  absl::Status Begin(const std::string& request_id, std::uint64_t fingerprint, std::optional<Response>* replay) {
    replay->reset();
    if (request_id.empty()) return absl::OkStatus();
    if (request_id.size() > kMaxRequestIdBytes) {
      return absl::InvalidArgumentError(
          absl::StrCat("request_id: ", request_id.size(), " bytes, at most ", kMaxRequestIdBytes));
    }
    std::lock_guard<std::mutex> lock(mutex_);
    auto [it, inserted] = entries_.try_emplace(request_id, Record{fingerprint, std::nullopt});
    if (inserted) return absl::OkStatus();
    if (!it->second.response.has_value()) {
      return absl::AbortedError("request_id: a call with this request_id is still in progress; retry later");
    }
    if (it->second.fingerprint != fingerprint) {
      return absl::FailedPreconditionError(
          "request_id: already used by a different request (request ids must be unique per create call)");
    }
    *replay = it->second.response;
    return absl::OkStatus();
  }
  void Done(const std::string& request_id, Response response) {
    if (request_id.empty()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = entries_.find(request_id); it != entries_.end()) it->second.response = std::move(response);
  }
  void Abandon(const std::string& request_id) { Forget(request_id); }
  void Forget(const std::string& request_id) {
    if (request_id.empty()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    entries_.erase(request_id);
  }
  int size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<int>(entries_.size());
  }

 private:
  struct Record {
    std::uint64_t fingerprint;
    std::optional<Response> response;  // empty while the first call runs
  };
  mutable std::mutex mutex_;
  std::map<std::string, Record> entries_;
};

}  // namespace atom::server
