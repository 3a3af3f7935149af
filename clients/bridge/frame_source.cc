// The sources of frame_source.h: conversion of the dataset loaders' scenes into frames, and the
// line-by-line JSON reader.
#include "clients/bridge/frame_source.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "clients/bridge/json_frame.h"
#include "clients/bridge/log.h"
#include "clients/dataset/pedestrian_data.h"

namespace atom::bridge {

absl::StatusOr<Recording> LoadRecording(const std::string& path, SourceFormat format, double seconds_per_frame_id) {
  const dataset::LoadOptions lenient{.lenient = true};
  absl::StatusOr<dataset::PedestrianScene> scene =
      format == SourceFormat::kCsv ? dataset::LoadTrajectoryCsv(path, lenient) : dataset::LoadSganFile(path, lenient);
  if (!scene.ok()) return scene.status();
  for (const dataset::BadLine& bad : scene->skipped) {
    LogLine(absl::StrCat(path, ":", bad.line, ": ", bad.reason, " (line skipped)"));
  }
  if (scene->frames.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": no observation could be read"));
  }
  const double scale = format == SourceFormat::kCsv ? 1.0 : seconds_per_frame_id;
  Recording recording;
  recording.frames.reserve(scene->frames.size());
  for (const dataset::Frame& in : scene->frames) {
    SourceFrame frame;
    frame.time = in.id * scale;
    frame.line = in.people.empty() ? 0 : in.people.front().line;
    frame.agents.reserve(in.people.size());
    for (const dataset::PedestrianObservation& p : in.people) {
      frame.agents.push_back(TrackedAgent{p.ped_id, p.position, p.velocity});
      recording.last_positions[p.ped_id] = p.position;
    }
    recording.frames.push_back(std::move(frame));
  }
  if (recording.frames.size() >= 2) {
    std::vector<double> steps;
    steps.reserve(recording.frames.size() - 1);
    for (std::size_t k = 1; k < recording.frames.size(); ++k) {
      steps.push_back(recording.frames[k].time - recording.frames[k - 1].time);
    }
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    recording.median_step = steps[steps.size() / 2];
  }
  return recording;
}

bool RecordingSource::Next(SourceFrame* frame) {
  if (next_ >= frames_.size()) return false;
  *frame = std::move(frames_[next_++]);
  return true;
}

JsonLinesSource::LineRead JsonLinesSource::ReadLine() {
  line_.clear();
  bool too_long = false;
  char chunk[4096];
  for (;;) {
    // istream::getline stores at most sizeof chunk - 1 bytes; a longer line sets failbit
    // without eofbit, and the rest follows in the next chunks. A read error (EISDIR, EIO) sets
    // badbit (the sentry catches what the streambuf throws).
    errno = 0;
    in_->getline(chunk, sizeof chunk);
    const std::streamsize got = in_->gcount();
    if (in_->bad()) return LineRead::kError;
    const bool delimited = !in_->fail() && !in_->eof();
    const std::size_t stored = static_cast<std::size_t>(got) - (delimited ? 1 : 0);
    if (!too_long && line_.size() + stored > kMaxLineBytes) {
      too_long = true;
      line_.clear();
      line_.shrink_to_fit();
    }
    if (!too_long) line_.append(chunk, stored);
    if (delimited) return too_long ? LineRead::kTooLong : LineRead::kLine;
    if (in_->eof()) {  // the last line without a newline, or the end
      if (got == 0 && line_.empty() && !too_long) return LineRead::kEnd;
      return too_long ? LineRead::kTooLong : LineRead::kLine;
    }
    in_->clear();  // a chunk of a long line
  }
}

bool JsonLinesSource::Next(SourceFrame* frame) {
  if (!status_.ok()) return false;
  for (;;) {
    const LineRead read = ReadLine();
    if (read == LineRead::kEnd) return false;
    if (read == LineRead::kError) {
      status_ = absl::DataLossError(absl::StrCat(name_, ": read error after line ", line_number_, ": ",
                                                 errno != 0 ? std::strerror(errno) : "I/O error"));
      return false;
    }
    ++line_number_;
    if (read == LineRead::kTooLong) {
      LogLine(absl::StrCat(name_, ":", line_number_, ": longer than ", kMaxLineBytes, " bytes (line skipped)"));
      continue;
    }
    if (absl::StripAsciiWhitespace(line_).empty()) continue;
    absl::StatusOr<SourceFrame> parsed = ParseJsonFrame(line_, previous_time_);
    if (!parsed.ok()) {
      LogLine(absl::StrCat(name_, ":", line_number_, ": ", parsed.status().message(), " (line skipped)"));
      continue;
    }
    *frame = *std::move(parsed);
    frame->line = line_number_;
    previous_time_ = frame->time;
    return true;
  }
}

}  // namespace atom::bridge
