// atom-bridge: feeds observed trajectories — a recorded file or a live tracker — into atomd's
// PredictorService and writes the predictions as JSON lines (output.h).
//
//   atom-bridge [--input PATH|-] [--format auto|sgan|csv|jsonl] [--out FILE]
//               [--server HOST:PORT] [--predictor KIND] [--robot ID]
//               [--humans ID,ID,...] [--goal ID:X,Y ...] [--oracle-goals] [--horizon H] [--dt S]
//               [--local-games K]
//               [--radius M] [--realtime] [--max-steps N] [--timeout S]
//               [--auth-token-file FILE] [--tls] [--tls-ca PEM] [--tls-server-name NAME]
//
// Sources (frame_source.h): ETH/UCY SGAN text files, CSV `t,id,x,y[,vx,vy]` files (header
// optional), JSON lines (json_frame.h) from a file or stdin. Agent sets, velocities and goals:
// observation_builder.h. Reconnects: reconnecting_predictor.h. A reader thread feeds the frames
// (paced at the data's rate with --realtime) into an unbounded queue (frame_queue.h); the main
// thread sends them in order (bridge.h).
//
// The predictor is any kind the server's ListPredictors offers (atomd: atom, game_static, cv, sf;
// an external PredictorService its own, e.g. clients/python/examples/external_predictor.py's
// kalman_cv): the bridge asks the server before reading the input, waiting for it like a session
// does when it is down, and refuses a kind it does not list or flags beyond its PredictorInfo.
//
// Exit status: 0 at the end of the input (or after --max-steps frames), 1 on a fatal error
// (authentication refused, unwritable output, a read error in the middle of the input), 2 on bad
// flags or an unreadable input file (missing, a directory). Bad input lines are never fatal.
// Numeric flags are range-checked, each error naming its flag: --timeout in (0, 86400] s, --dt
// in (0, 3600] s, --radius in (0, 100] m (finite: no nan/inf), ids and --max-steps within int64.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "clients/bridge/bridge.h"
#include "clients/bridge/frame_queue.h"
#include "clients/bridge/frame_source.h"
#include "clients/bridge/log.h"
#include "clients/bridge/output.h"
#include "clients/bridge/reconnecting_predictor.h"
#include "clients/cpp/predictor_client.h"

namespace atom::bridge {
namespace {

constexpr char kFooter[] = R"(Agents: a predictor session has a fixed agent set. With --humans it is those ids plus
--robot; a frame missing one of them gives a "skipped" line, other people are ignored. Without
--humans it is every agent of the frame; when that set changes (people come and go) a new
session is opened, and the predictor's state (AToM's theta estimate) restarts. Frames with no
human or more than 16 agents (64 with --local-games) are skipped. Velocities: the source's vx,vy, else the backward
difference to the previous frame, else 0. Goals: --goal, else --oracle-goals, else 10 m ahead
along the velocity.

Output: one JSON line per input frame: {"step","t","session","predictor","agents":[{"id",
"kind","x","y","vx","vy","trajectory":[[x,y] x horizon],"theta"}],"theta_cov","solver",
"wall_time_s"}, or {"step","t","skipped":why}, or {"step","t","error":msg}.
JSON-lines input: {"t":12.4,"agents":[{"id":3,"x":1.2,"y":-0.5,"vx":0.9,"vy":0.0}]}
(vx,vy optional; t strictly increasing). Bad input lines are reported on stderr with their
line number and skipped.

Server restarts: on UNAVAILABLE, DEADLINE_EXCEEDED, CANCELLED, ABORTED or a lost session
(NOT_FOUND) the bridge reconnects with backoff 0.1 s doubling to 5 s, forever, opens a new
session (the predictor's state restarts; noted on stderr and by a new "session" number) and
sends every buffered observation in order: none is lost.
)";

struct Args {
  std::string input = "-";
  std::string format = "auto";
  std::string out;
  std::string server = "127.0.0.1:50051";
  std::string predictor = "atom";
  std::optional<std::int64_t> robot;
  std::vector<std::int64_t> humans;
  std::vector<std::string> goals;
  bool oracle_goals = false;
  int horizon = 12;
  int local_games = 0;
  std::optional<double> dt;
  double radius = 0.25;
  bool realtime = false;
  std::int64_t max_steps = 0;
  double timeout_s = 10.0;
  std::string auth_token_file;
  bool tls = false;
  std::string tls_ca;
  std::string tls_server_name;
};

// Upper bounds of the numeric flags: far beyond any real use, and small enough that the
// deadline and pacing arithmetic (absl::Duration, steady_clock's int64 nanoseconds) stays exact.
constexpr double kMaxTimeoutS = 86400.0;  // --timeout: one day per call
constexpr double kMaxDtS = 3600.0;        // --dt: one frame an hour
constexpr double kMaxRadiusM = 100.0;     // --radius
constexpr double kMaxRealtimeGapS = 1e9;  // --realtime: a later t is paced as if it were this

// A flag error: the message on stderr, exit status 2.
int BadFlag(const std::string& message) {
  std::cerr << "atom-bridge: " << message << " (see --help)\n";
  return 2;
}

// A CLI11 check of a real-valued flag: a finite number in (low, high] — "nan", "inf" and
// numbers beyond double's range are refused (CLI::PositiveNumber lets NaN through). CLI11
// prefixes the message with the flag's name.
CLI::Validator FiniteIn(double low, double high) {
  return CLI::Validator(
      [low, high](std::string& text) -> std::string {
        double v = 0.0;
        if (!absl::SimpleAtod(text, &v) || !std::isfinite(v))
          return absl::StrCat("'", text, "' is not a finite number");
        if (!(v > low && v <= high)) return absl::StrCat(text, " is not in (", low, ", ", high, "]");
        return std::string();
      },
      absl::StrCat("NUMBER in (", low, ", ", high, "]"));
}

// A CLI11 check of an integer id or count: one that fits an int64 (CLI11 2.1 saturates
// 99999999999999999999 to 2^63 - 1 silently). Applied to each element of a list.
CLI::Validator Int64() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::int64_t v = 0;
        if (!absl::SimpleAtoi(text, &v)) return absl::StrCat("'", text, "' is not an integer in [-2^63, 2^63 - 1]");
        return std::string();
      },
      "INT64");
}

// "ID:X,Y" → (id, goal); false with `error` naming what is wrong.
bool ParseGoal(const std::string& spec, std::int64_t* id, Vec2* goal, std::string* error) {
  const std::vector<std::string> parts = absl::StrSplit(spec, absl::ByAnyChar(":,"));
  double x = 0.0, y = 0.0;
  if (parts.size() != 3 || !absl::SimpleAtoi(absl::StripAsciiWhitespace(parts[0]), id) ||
      !absl::SimpleAtod(absl::StripAsciiWhitespace(parts[1]), &x) ||
      !absl::SimpleAtod(absl::StripAsciiWhitespace(parts[2]), &y) || !std::isfinite(x) || !std::isfinite(y)) {
    *error = absl::StrCat("--goal '", spec, "': expected ID:X,Y with an integer id and finite metres, e.g. 3:1.5,-2");
    return false;
  }
  *goal = Vec2(x, y);
  return true;
}

std::optional<SourceFormat> ResolveFormat(const std::string& format, const std::string& input) {
  if (format == "sgan") return SourceFormat::kSgan;
  if (format == "csv") return SourceFormat::kCsv;
  if (format == "jsonl") return SourceFormat::kJsonLines;
  if (format != "auto") return std::nullopt;
  if (input == "-") return SourceFormat::kJsonLines;
  const std::string lower = absl::AsciiStrToLower(input);
  if (absl::EndsWith(lower, ".csv")) return SourceFormat::kCsv;
  if (absl::EndsWith(lower, ".jsonl") || absl::EndsWith(lower, ".ndjson") || absl::EndsWith(lower, ".json")) {
    return SourceFormat::kJsonLines;
  }
  return SourceFormat::kSgan;
}

// Everything the reader thread owns (shared, so a detached reader never outlives it).
struct Reader {
  std::unique_ptr<std::ifstream> file;
  std::unique_ptr<FrameSource> source;
  FrameQueue queue;
  bool realtime = false;

  absl::Status status;  // set before queue.Close(): the source's read error, if any

  void Run() {
    try {
      const auto start = std::chrono::steady_clock::now();
      std::optional<double> first_time;
      SourceFrame frame;
      while (source->Next(&frame)) {
        if (realtime) {
          if (!first_time.has_value()) first_time = frame.time;
          // t is any finite double: a jump of 1e300 s must not overflow the int64 nanoseconds.
          const double offset = std::min(frame.time - *first_time, kMaxRealtimeGapS);
          std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                    std::chrono::duration<double>(offset)));
        }
        queue.Push(std::move(frame));
      }
      status = source->status();
    } catch (const std::exception& e) {  // a last resort (e.g. bad_alloc): end the input, say why
      status = absl::InternalError(absl::StrCat("reading the input: ", e.what()));
    }
    queue.Close();
  }
};

// What the flags resolve to, beyond Args.
struct Setup {
  SourceFormat format = SourceFormat::kJsonLines;
  SelectionSpec selection;
  std::map<std::int64_t, Vec2> given_goals;  // --goal
  double dt = 0.0;                           // s per frame and per predicted step

  bool recorded() const { return format != SourceFormat::kJsonLines; }
};

// Phase 1, the command line into `args`. Each phase returns nullopt to go on, or the exit status.
std::optional<int> ParseCommandLine(int argc, char** argv, Args* args) {
  CLI::App app{
      "atom-bridge: feeds observed trajectories (ETH/UCY or CSV files, or a live tracker's JSON lines "
      "on stdin) into atomd's PredictorService and writes the predictions as JSON lines"};
  app.add_option("--input", args->input, "trajectory file, or - for JSON lines on stdin")->capture_default_str();
  app.add_option("--format", args->format,
                 "auto (by name: - or .jsonl/.ndjson/.json → jsonl, .csv → csv, else sgan), sgan (ETH/UCY "
                 "'frame ped x y'), csv ('t,id,x,y[,vx,vy]'), jsonl")
      ->capture_default_str();
  app.add_option("--out", args->out, "write the JSON lines to FILE instead of stdout");
  app.add_option("--server", args->server, "atomd address host:port")->capture_default_str();
  app.add_option("--predictor", args->predictor,
                 "predictor kind, one the server's ListPredictors offers (atomd: atom, game_static, cv, sf)")
      ->capture_default_str();
  app.add_option("--robot", args->robot, "id of the agent that is the robot (optional)")->check(Int64());
  app.add_option("--humans", args->humans, "fixed set of human ids, comma-separated (default: every agent of a frame)")
      ->delimiter(',')
      ->check(Int64());
  app.add_option("--goal", args->goals, "goal of an agent, ID:X,Y (repeatable)");
  app.add_flag("--oracle-goals", args->oracle_goals,
               "files only: every agent's goal is its last position in the file (--goal overrides)");
  app.add_option("--horizon", args->horizon, "predicted steps")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxHorizon));
  app.add_option("--local-games", args->local_games,
                 "K > 0: frames of up to 64 agents, AToM (atom, game_static) playing those of more than K + 1 as "
                 "local interaction games, each agent's game with its K nearest neighbours; 0: at most 16 agents "
                 "a frame, AToM's joint game")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxSceneAgents - 1));
  app.add_option("--dt", args->dt,
                 "seconds between frames = per predicted step (default: 0.4 for sgan, whose frame ids are 10 per "
                 "step; the median frame step of a csv file; required for jsonl)")
      ->check(FiniteIn(0.0, kMaxDtS));
  app.add_option("--radius", args->radius, "agent radius (m)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, kMaxRadiusM));
  app.add_flag("--realtime", args->realtime, "release the frames at the data's rate (by their t)");
  app.add_option("--max-steps", args->max_steps, "stop after N frames (0: all)")
      ->capture_default_str()
      ->check(Int64() & CLI::NonNegativeNumber);
  app.add_option(
         "--timeout", args->timeout_s,
         "deadline of each call to the server (s); a slower answer counts as a server failure (reconnect, retry)")
      ->capture_default_str()
      ->check(FiniteIn(0.0, kMaxTimeoutS));
  app.add_option("--auth-token-file", args->auth_token_file, "file holding the bearer token atomd requires");
  app.add_flag("--tls", args->tls, "TLS with the system's root certificates");
  app.add_option("--tls-ca", args->tls_ca, "PEM CA file to verify the server with (implies --tls)");
  app.add_option("--tls-server-name", args->tls_server_name, "expected name in the server's certificate");
  app.footer(kFooter);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return std::nullopt;
}

// Phase 2, the checks across flags: the source format, the agent selection and the goals.
std::optional<int> CheckFlags(const Args& args, Setup* setup) {
  if (args.predictor.empty()) return BadFlag("--predictor: empty");
  const std::optional<SourceFormat> format = ResolveFormat(args.format, args.input);
  if (!format.has_value()) {
    return BadFlag(absl::StrCat("--format '", args.format, "': expected auto, sgan, csv or jsonl"));
  }
  if (args.input == "-" && *format != SourceFormat::kJsonLines) {
    return BadFlag("--input -: stdin is read as JSON lines only (give sgan/csv data as a file)");
  }
  for (std::size_t i = 0; i < args.humans.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (args.humans[i] == args.humans[j]) return BadFlag(absl::StrCat("--humans: id ", args.humans[i], " twice"));
    }
    if (args.humans[i] == args.robot) {
      return BadFlag(absl::StrCat("--humans: id ", args.humans[i], " is the --robot"));
    }
  }
  const int max_agents = args.local_games > 0 ? kMaxSceneAgents : kMaxAgents;
  if (static_cast<int>(args.humans.size()) + (args.robot.has_value() ? 1 : 0) > max_agents) {
    return BadFlag(absl::StrCat("--humans/--robot: ", args.humans.size() + (args.robot.has_value() ? 1 : 0),
                                " agents, more than the predictor's limit of ", max_agents,
                                args.local_games > 0 ? "" : " (64 with --local-games)"));
  }
  setup->selection.max_agents = max_agents;
  setup->format = *format;
  setup->selection.humans = args.humans;
  setup->selection.robot = args.robot;
  for (const std::string& spec : args.goals) {
    std::int64_t id = 0;
    Vec2 goal;
    std::string error;
    if (!ParseGoal(spec, &id, &goal, &error)) return BadFlag(error);
    if (!setup->given_goals.emplace(id, goal).second)
      return BadFlag(absl::StrCat("--goal: agent ", id, " given twice"));
    if (!args.humans.empty() && id != args.robot &&
        std::find(args.humans.begin(), args.humans.end(), id) == args.humans.end()) {
      return BadFlag(absl::StrCat("--goal ", spec, ": agent ", id, " is not in --humans/--robot"));
    }
  }
  if (args.oracle_goals && !setup->recorded()) {
    return BadFlag("--oracle-goals needs a recorded sgan or csv file (a live JSON-lines source has no last position)");
  }
  if (!args.dt.has_value() && *format == SourceFormat::kJsonLines) {
    return BadFlag("--dt is required with a JSON-lines source (its frame rate is not known in advance)");
  }
  return std::nullopt;
}

// Phase 3, the session and client options (files read now, so that a bad path is a flag error).
std::optional<int> ConfigureSession(const Args& args, SessionSpec* session) {
  session->kind = args.predictor;
  session->horizon = args.horizon;
  session->config.atom.local_game_neighbours = args.local_games;
  session->radius = args.radius;
  session->client.address = args.server;
  session->client.timeout = absl::Seconds(args.timeout_s);
  if (!args.auth_token_file.empty()) {
    absl::StatusOr<std::string> token = client::ReadTextFile(args.auth_token_file);
    if (!token.ok()) return BadFlag(absl::StrCat("--auth-token-file: ", token.status().message()));
    session->client.auth_token = std::string(absl::StripAsciiWhitespace(*token));
    if (session->client.auth_token.empty()) return BadFlag("--auth-token-file: the file holds no token");
  }
  session->client.tls = args.tls || !args.tls_ca.empty();
  if (!args.tls_ca.empty()) {
    absl::StatusOr<std::string> pem = client::ReadTextFile(args.tls_ca);
    if (!pem.ok()) return BadFlag(absl::StrCat("--tls-ca: ", pem.status().message()));
    session->client.tls_root_certs_pem = *pem;
  }
  session->client.tls_server_name = args.tls_server_name;
  return std::nullopt;
}

// Phase 4, the source the reader thread will read; resolves --dt (and the oracle goals) from a
// recorded file.
std::optional<int> OpenSource(const Args& args, Setup* setup, Reader* reader) {
  const SourceFormat format = setup->format;
  if (args.input != "-") {
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(args.input, ec);
    if (std::filesystem::is_directory(st)) {
      return BadFlag(absl::StrCat("--input '", args.input, "': is a directory; give a file, or - for stdin"));
    }
  }
  reader->realtime = args.realtime;
  setup->dt = args.dt.value_or(0.4);  // CheckFlags: a JSON-lines source has its --dt
  if (setup->recorded()) {
    absl::StatusOr<Recording> recording = absl::UnknownError("not read");
    try {  // the loaders read through istreambuf_iterator, whose read errors are exceptions
      recording = LoadRecording(args.input, format, setup->dt / 10.0);
    } catch (const std::exception& e) {
      return BadFlag(absl::StrCat("--input '", args.input, "': cannot be read (", e.what(), ")"));
    }
    if (!recording.ok()) return BadFlag(absl::StrCat("--input: ", recording.status().message()));
    if (format == SourceFormat::kCsv && !args.dt.has_value()) {
      if (!recording->median_step.has_value()) {
        return BadFlag(absl::StrCat("--dt: cannot be inferred from ", args.input, " (fewer than two frames); give it"));
      }
      if (!(*recording->median_step > 0.0 && *recording->median_step <= kMaxDtS)) {
        return BadFlag(absl::StrCat("--dt: the median time step of ", args.input, " is ", *recording->median_step,
                                    " s, not in (0, ", kMaxDtS, "]; give --dt"));
      }
      setup->dt = *recording->median_step;
    }
    if (args.oracle_goals) setup->selection.goals = recording->last_positions;
    reader->source = std::make_unique<RecordingSource>(std::move(recording->frames));
  } else if (args.input == "-") {
    reader->source = std::make_unique<JsonLinesSource>(&std::cin, "<stdin>");
  } else {
    reader->file = std::make_unique<std::ifstream>(args.input);
    if (!*reader->file) return BadFlag(absl::StrCat("--input: cannot open '", args.input, "'"));
    reader->source = std::make_unique<JsonLinesSource>(reader->file.get(), args.input);
  }
  for (const auto& [id, goal] : setup->given_goals) setup->selection.goals[id] = goal;
  return std::nullopt;
}

// Phase 5, --predictor (and the agent and horizon limits) against the server's ListPredictors.
// Transient failures (the server is not up yet) are retried with the sessions' backoff, forever.
std::optional<int> CheckPredictor(const Args& args, const SessionSpec& session) {
  absl::Duration backoff = session.backoff_initial;
  for (;;) {
    absl::StatusOr<std::shared_ptr<client::Connection>> connection = client::Connection::Create(session.client);
    if (!connection.ok()) return BadFlag(absl::StrCat("--server ", args.server, ": ", connection.status().message()));
    const absl::StatusOr<v1::ListPredictorsResponse> listed = client::PredictorClient(*connection).ListPredictors();
    if (!listed.ok() && IsTransient(listed.status())) {
      LogLine(absl::StrCat("--server ", args.server, ": ", listed.status().ToString(), "; asking again in ",
                           absl::FormatDuration(backoff)));
      std::this_thread::sleep_for(absl::ToChronoNanoseconds(backoff));
      backoff = std::min(2 * backoff, session.backoff_max);
      continue;
    }
    if (!listed.ok()) {
      LogLine(absl::StrCat("fatal: --server ", args.server, ": ", listed.status().ToString()));
      return 1;
    }
    const auto& kinds = listed->kinds();
    if (std::find(kinds.begin(), kinds.end(), args.predictor) == kinds.end()) {
      return BadFlag(absl::StrCat("--predictor '", args.predictor, "': the server at ", args.server,
                                  " does not offer it (it offers: ", absl::StrJoin(kinds, ", "), ")"));
    }
    for (const v1::PredictorInfo& info : listed->predictors()) {
      if (info.kind() != args.predictor) continue;
      const std::size_t agents = args.humans.size() + (args.robot.has_value() ? 1 : 0);
      if (info.max_agents() > 0 && agents > info.max_agents()) {
        return BadFlag(absl::StrCat("--humans/--robot: ", agents, " agents, more than predictor '", args.predictor,
                                    "' takes (", info.max_agents(), ")"));
      }
      if (info.max_horizon() > 0 && static_cast<std::uint32_t>(args.horizon) > info.max_horizon()) {
        return BadFlag(absl::StrCat("--horizon ", args.horizon, ": more than predictor '", args.predictor, "' takes (",
                                    info.max_horizon(), ")"));
      }
    }
    return std::nullopt;
  }
}

int Main(int argc, char** argv) {
  Args args;
  Setup setup;
  SessionSpec session;
  auto reader = std::make_shared<Reader>();
  if (std::optional<int> exit = ParseCommandLine(argc, argv, &args)) return *exit;
  if (std::optional<int> exit = CheckFlags(args, &setup)) return *exit;
  if (std::optional<int> exit = ConfigureSession(args, &session)) return *exit;
  if (std::optional<int> exit = OpenSource(args, &setup, reader.get())) return *exit;
  if (std::optional<int> exit = CheckPredictor(args, session)) return *exit;
  session.dt = setup.dt;

  // Phase 6, the run: the reader thread feeds the queue, this thread answers it in order.
  std::ofstream out_file;
  if (!args.out.empty()) {
    out_file.open(args.out, std::ios::out | std::ios::trunc);
    if (!out_file) return BadFlag(absl::StrCat("--out: cannot open '", args.out, "' for writing"));
  }
  signal(SIGPIPE, SIG_IGN);  // a closed stdout shows up as a failed write
  OutputWriter writer(args.out.empty() ? &std::cout : &out_file, args.predictor);

  BridgeOptions options{
      .session = std::move(session), .selection = std::move(setup.selection), .max_steps = args.max_steps};
  std::thread reader_thread([reader] { reader->Run(); });
  const absl::Status status = RunBridge(options, &reader->queue, &writer);
  // Done with the input before its end (--max-steps or a fatal error): do not wait for stdin.
  const bool input_ended = reader->queue.closed();
  if (input_ended) {
    reader_thread.join();
  } else {
    reader_thread.detach();
  }
  if (!status.ok()) {
    LogLine(absl::StrCat("fatal: ", status.ToString()));
    return 1;
  }
  if (input_ended && !reader->status.ok()) {  // the frames before the error were all answered
    LogLine(absl::StrCat("fatal: --input: ", reader->status.message()));
    return 1;
  }
  if (!args.out.empty()) out_file.close();
  if (!(args.out.empty() ? std::cout.flush().good() && std::fflush(stdout) == 0 : !out_file.fail())) {
    LogLine(absl::StrCat("fatal: cannot write the output to ", args.out.empty() ? "stdout" : args.out));
    return 1;
  }
  return 0;
}

}  // namespace
}  // namespace atom::bridge

int main(int argc, char** argv) {
  try {
    return atom::bridge::Main(argc, argv);
  } catch (const std::exception& e) {  // a last resort: every known source of exceptions is handled
    atom::bridge::LogLine(absl::StrCat("fatal: unexpected error: ", e.what()));
    return 1;
  }
}
