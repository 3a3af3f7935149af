// Registry<T>: the server's table of live environments or predictor sessions, by opaque id.
//
// Concurrency. The table has its own mutex (held only for lookups/inserts/removals). Each
// entry has a mutex that serialises every call on that id, so concurrent calls on one env or
// session run one after the other and different ids never share state. Find() returns a
// Lease, which marks the entry busy (the idle reaper skips busy entries) and, once locked,
// gives access to the value; an entry removed while a call waited for it reads as closed and
// the call answers NOT_FOUND.
//
// Lifecycle. Add (RESOURCE_EXHAUSTED at the limit) → Find/Lease per call → Remove (CloseEnv /
// CloseSession), TakeIdle (reclaimed after the idle timeout) or TakeAll (server shutdown).
// Removed entries are marked closed under their mutex, i.e. after any in-flight call on them.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace atom::server {

inline std::int64_t MonotonicNanos() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

template <typename T>
class Registry {
 public:
  struct Entry {
    Entry(std::string id_in, std::string label_in, T value_in)
        : id(std::move(id_in)), label(std::move(label_in)), value(std::move(value_in)) {}

    const std::string id;
    const std::string label;
    const std::int64_t created_ns = MonotonicNanos();
    std::mutex mutex;     // serialises calls on this id
    T value;              // guarded by mutex
    bool closed = false;  // guarded by mutex
    int active = 0;       // guarded by the registry's mutex: leases alive
    std::atomic<std::int64_t> last_used_ns{MonotonicNanos()};
  };
  using EntryPtr = std::shared_ptr<Entry>;

  // A busy mark on an entry; Lock() waits for the entry's mutex.
  class Lease {
   public:
    Lease(Registry* registry, EntryPtr entry) : registry_(registry), entry_(std::move(entry)) {}
    Lease(Lease&& other) noexcept
        : registry_(other.registry_), entry_(std::move(other.entry_)), lock_(std::move(other.lock_)) {}
    Lease& operator=(Lease&&) = delete;
    ~Lease() {
      if (entry_ == nullptr) return;
      entry_->last_used_ns.store(MonotonicNanos(), std::memory_order_relaxed);
      if (lock_.owns_lock()) lock_.unlock();
      registry_->Release(*entry_);
    }

    // NOT_FOUND if the entry was removed meanwhile.
    absl::Status Lock() {
      lock_ = std::unique_lock<std::mutex>(entry_->mutex);
      if (entry_->closed) {
        return absl::NotFoundError(absl::StrCat(registry_->field_, ": '", entry_->id, "' was closed"));
      }
      return absl::OkStatus();
    }
    // Lock() without waiting: false if another call holds the entry (nothing is locked then).
    bool TryLock(absl::Status* status) {
      std::unique_lock<std::mutex> lock(entry_->mutex, std::try_to_lock);
      if (!lock.owns_lock()) return false;
      lock_ = std::move(lock);
      *status = entry_->closed ? absl::NotFoundError(absl::StrCat(registry_->field_, ": '", entry_->id, "' was closed"))
                               : absl::OkStatus();
      return true;
    }
    Entry& entry() const { return *entry_; }
    T& value() const { return entry_->value; }  // only while locked

   private:
    Registry* registry_;
    EntryPtr entry_;
    std::unique_lock<std::mutex> lock_;
  };

  // prefix: of generated ids ("env" → "env-<32 hex digits>"); field: the request field that
  // carries the id, for messages ("env_id").
  Registry(std::string prefix, std::string field, int max_entries)
      : prefix_(std::move(prefix)), field_(std::move(field)), max_entries_(max_entries) {}

  const std::string& field() const { return field_; }
  int max_entries() const { return max_entries_; }

  int size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<int>(entries_.size());
  }

  // RESOURCE_EXHAUSTED if the table is full (checked again by Add).
  absl::Status CheckCapacity() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return CapacityLocked();
  }

  absl::StatusOr<EntryPtr> Add(T value, std::string label) {
    std::string id = NewId();
    auto entry = std::make_shared<Entry>(id, std::move(label), std::move(value));
    std::lock_guard<std::mutex> lock(mutex_);
    if (absl::Status s = CapacityLocked(); !s.ok()) return s;
    entries_.emplace(std::move(id), entry);
    return entry;
  }

  // INVALID_ARGUMENT for an empty id, NOT_FOUND for an unknown one.
  absl::StatusOr<Lease> Find(std::string_view id) {
    if (id.empty()) return absl::InvalidArgumentError(absl::StrCat(field_, ": empty"));
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = entries_.find(id);
    if (it == entries_.end()) {
      return absl::NotFoundError(absl::StrCat(field_, ": no ", prefix_, " '", Printable(id),
                                              "' (never created, closed, or reclaimed after being idle)"));
    }
    ++it->second->active;
    return Lease(this, it->second);
  }

  // Removes the entry and marks it closed once any in-flight call on it has finished.
  // INVALID_ARGUMENT / NOT_FOUND as Find.
  absl::StatusOr<EntryPtr> Remove(std::string_view id) {
    if (id.empty()) return absl::InvalidArgumentError(absl::StrCat(field_, ": empty"));
    EntryPtr entry;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = entries_.find(id);
      if (it == entries_.end()) {
        return absl::NotFoundError(absl::StrCat(field_, ": no ", prefix_, " '", Printable(id), "'"));
      }
      entry = std::move(it->second);
      entries_.erase(it);
    }
    MarkClosed(*entry);
    return entry;
  }

  // Removes (and marks closed) every entry unused for at least timeout_ns and not busy.
  std::vector<EntryPtr> TakeIdle(std::int64_t timeout_ns) {
    std::vector<EntryPtr> taken;
    const std::int64_t now = MonotonicNanos();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto it = entries_.begin(); it != entries_.end();) {
        const Entry& e = *it->second;
        if (e.active == 0 && now - e.last_used_ns.load(std::memory_order_relaxed) >= timeout_ns) {
          taken.push_back(std::move(it->second));
          it = entries_.erase(it);
        } else {
          ++it;
        }
      }
    }
    for (const EntryPtr& e : taken) MarkClosed(*e);
    return taken;
  }

  std::vector<EntryPtr> TakeAll() {
    std::vector<EntryPtr> taken;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (auto& [id, entry] : entries_) taken.push_back(std::move(entry));
      entries_.clear();
    }
    for (const EntryPtr& e : taken) MarkClosed(*e);
    return taken;
  }

 private:
  void Release(Entry& entry) {
    std::lock_guard<std::mutex> lock(mutex_);
    --entry.active;
  }

  static void MarkClosed(Entry& entry) {
    std::lock_guard<std::mutex> lock(entry.mutex);
    entry.closed = true;
  }

  absl::Status CapacityLocked() const {
    if (static_cast<int>(entries_.size()) >= max_entries_) {
      return absl::ResourceExhaustedError(absl::StrCat("too many open ", prefix_, "s: the server's limit is ",
                                                       max_entries_,
                                                       " (close some, or wait for idle ones to be reclaimed)"));
    }
    return absl::OkStatus();
  }

  // Unguessable ids: 128 bits from the OS's random source.
  std::string NewId() {
    std::random_device rd;
    std::uint64_t hi = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
    std::uint64_t lo = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
    return absl::StrFormat("%s-%016x%016x", prefix_, hi, lo);
  }

  // Ids echoed in messages: bounded and printable (a client may send anything).
  static std::string Printable(std::string_view id) {
    std::string out;
    for (char c : id.substr(0, 80)) out.push_back(c >= 0x20 && c < 0x7f ? c : '?');
    if (id.size() > 80) out += "...";
    return out;
  }

  const std::string prefix_;
  const std::string field_;
  const int max_entries_;
  mutable std::mutex mutex_;
  std::map<std::string, EntryPtr, std::less<>> entries_;
};

}  // namespace atom::server
