// The sources of frame_source.h: conversion of the dataset loaders' scenes into frames, and the
// line-by-line JSON reader.
#include "clients/bridge/frame_source.h"

#include <algorithm>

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

bool JsonLinesSource::Next(SourceFrame* frame) {
  while (std::getline(*in_, line_)) {
    ++line_number_;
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
  return false;
}

}  // namespace atom::bridge
