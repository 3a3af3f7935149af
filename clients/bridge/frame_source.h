// atom-bridge's observation sources, one frame after another:
//
//  Recording       a whole file loaded up front with the dataset loaders of
//                  clients/dataset/pedestrian_data.h in lenient mode (bad lines are reported on
//                  stderr as FILE:LINE: reason and skipped):
//                    SGAN text (ETH/UCY `frame ped x y`): t = frame id · seconds_per_frame_id
//                      (one annotated step = 10 frame ids = dt, so dt/10 s per id);
//                    CSV `t,id,x,y[,vx,vy]`: t as written (seconds).
//                  It also knows every agent's last position in the file (--oracle-goals) and
//                  the median time step between frames (the CSV default of --dt).
//  JsonLinesSource JSON lines read as they come (a live tracker on stdin, or a file), schema in
//                  json_frame.h; a bad line (not JSON, a number beyond double's range, a field
//                  missing or of the wrong type, longer than kMaxLineBytes) is reported as
//                  SOURCE:LINE: reason and skipped. A read error ends the source (status()).
//
// Sources are read by one thread (the reader) and never shared.
#pragma once

#include <cstdint>
#include <istream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "clients/bridge/frame.h"

namespace atom::bridge {

enum class SourceFormat { kSgan, kCsv, kJsonLines };

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // The next frame; false at the end of the source (or after a read error: see status()).
  virtual bool Next(SourceFrame* frame) = 0;
  // Not OK once the source could not be read any further (the frames before it were given).
  virtual absl::Status status() const { return absl::OkStatus(); }
};

struct Recording {
  std::vector<SourceFrame> frames;
  std::map<std::int64_t, Vec2> last_positions;  // per id, its position in its last frame
  std::optional<double> median_step;            // s; nullopt with fewer than two frames
};

// NotFound if the file cannot be opened; InvalidArgument if not one line could be read.
absl::StatusOr<Recording> LoadRecording(const std::string& path, SourceFormat format, double seconds_per_frame_id);

class RecordingSource final : public FrameSource {
 public:
  explicit RecordingSource(std::vector<SourceFrame> frames) : frames_(std::move(frames)) {}
  bool Next(SourceFrame* frame) override;

 private:
  std::vector<SourceFrame> frames_;
  std::size_t next_ = 0;
};

class JsonLinesSource final : public FrameSource {
 public:
  // A longer line is skipped without being held in memory (16 agents take about 2 KB).
  static constexpr std::size_t kMaxLineBytes = 1 << 20;

  // `name` is how messages call the source ("<stdin>" or the path).
  JsonLinesSource(std::istream* in, std::string name) : in_(in), name_(std::move(name)) {}
  bool Next(SourceFrame* frame) override;
  absl::Status status() const override { return status_; }

 private:
  enum class LineRead { kLine, kTooLong, kEnd, kError };
  // The next line (without its newline) into line_.
  LineRead ReadLine();

  std::istream* in_;
  absl::Status status_;
  std::string name_;
  std::string line_;
  int line_number_ = 0;
  std::optional<double> previous_time_;
};

}  // namespace atom::bridge
